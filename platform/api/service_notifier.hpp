// The service manager's side channel: readiness, watchdog pings, a status line (sd_notify).
#pragma once

#include <cstdint>

namespace moodcam {

class ServiceNotifier
{
public:
	virtual ~ServiceNotifier() = default;
	virtual void ready() noexcept = 0; // READY=1
	virtual void watchdog() noexcept = 0; // WATCHDOG=1
	virtual void status(const char *text) noexcept = 0; // STATUS=text
	virtual void stopping() noexcept = 0; // STOPPING=1
	// The watchdog period the manager expects pings within; 0 when there is no watchdog.
	virtual std::int64_t watchdogIntervalNs() const noexcept = 0;
};

// Outside a service manager: every call does nothing.
class NullNotifier final : public ServiceNotifier
{
public:
	void ready() noexcept override {}
	void watchdog() noexcept override {}
	void status(const char *) noexcept override {}
	void stopping() noexcept override {}
	std::int64_t watchdogIntervalNs() const noexcept override { return 0; }
};

} // namespace moodcam
