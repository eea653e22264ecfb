// A ServiceNotifier and a HealthLog that remember every call, for tests.
#pragma once

#include "platform/api/health_log.hpp"
#include "platform/api/service_notifier.hpp"

#include <mutex>
#include <string>
#include <vector>

namespace moodcam {

class RecordingNotifier final : public ServiceNotifier
{
public:
	explicit RecordingNotifier(std::int64_t watchdogNs = 0) : watchdogNs_(watchdogNs) {}
	void ready() noexcept override { add("READY=1"); }
	void watchdog() noexcept override { add("WATCHDOG=1"); }
	void status(const char *text) noexcept override { add(std::string("STATUS=") + text); }
	void stopping() noexcept override { add("STOPPING=1"); }
	std::int64_t watchdogIntervalNs() const noexcept override { return watchdogNs_; }

	std::vector<std::string> messages() const
	{
		std::lock_guard<std::mutex> lock(mutex_);
		return messages_;
	}
	int count(const std::string &prefix) const
	{
		int n = 0;
		for (const std::string &m : messages())
			n += m.rfind(prefix, 0) == 0;
		return n;
	}

private:
	void add(std::string m) noexcept
	{
		std::lock_guard<std::mutex> lock(mutex_);
		messages_.push_back(std::move(m));
	}
	std::int64_t watchdogNs_;
	mutable std::mutex mutex_;
	std::vector<std::string> messages_;
};

class RecordingHealthLog final : public HealthLog
{
public:
	void record(const HealthRecord &r) noexcept override
	{
		std::lock_guard<std::mutex> lock(mutex_);
		records_.push_back(r);
	}
	void event(ServiceEvent e, const char *detail) noexcept override
	{
		std::lock_guard<std::mutex> lock(mutex_);
		events_.push_back({ e, detail ? detail : "" });
	}
	std::vector<HealthRecord> records() const
	{
		std::lock_guard<std::mutex> lock(mutex_);
		return records_;
	}
	std::vector<std::pair<ServiceEvent, std::string>> events() const
	{
		std::lock_guard<std::mutex> lock(mutex_);
		return events_;
	}

private:
	mutable std::mutex mutex_;
	std::vector<HealthRecord> records_;
	std::vector<std::pair<ServiceEvent, std::string>> events_;
};

} // namespace moodcam
