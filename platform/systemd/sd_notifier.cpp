// sd_notify messages; the watchdog interval comes from WATCHDOG_USEC via sd_watchdog_enabled.
#include "platform/systemd/sd_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdio>
#include <cstdlib>

namespace moodcam {

namespace {

class SdNotifier final : public ServiceNotifier
{
public:
	SdNotifier()
	{
		std::uint64_t usec = 0;
		if (sd_watchdog_enabled(0, &usec) > 0)
			watchdogNs_ = static_cast<std::int64_t>(usec) * 1000;
	}
	void ready() noexcept override { sd_notify(0, "READY=1"); }
	void watchdog() noexcept override { sd_notify(0, "WATCHDOG=1"); }
	void stopping() noexcept override { sd_notify(0, "STOPPING=1"); }
	void status(const char *text) noexcept override
	{
		char buf[256];
		std::snprintf(buf, sizeof buf, "STATUS=%s", text);
		sd_notify(0, buf);
	}
	std::int64_t watchdogIntervalNs() const noexcept override { return watchdogNs_; }

private:
	std::int64_t watchdogNs_ = 0;
};

} // namespace

std::unique_ptr<ServiceNotifier> makeSdNotifier()
{
	const char *socket = std::getenv("NOTIFY_SOCKET");
	if (!socket || !*socket)
		return nullptr;
	return std::make_unique<SdNotifier>();
}

} // namespace moodcam
