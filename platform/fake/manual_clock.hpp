// A clock that moves only when told: sleeping jumps straight to the deadline.
#pragma once

#include "core/base/clock.hpp"

#include <atomic>

namespace moodcam {

class ManualClock final : public Clock
{
public:
	explicit ManualClock(std::int64_t startNs = 0) : now_(startNs) {}

	std::int64_t nowNs() const noexcept override { return now_.load(); }
	void sleepUntilNs(std::int64_t deadlineNs) noexcept override
	{
		std::int64_t now = now_.load();
		while (deadlineNs > now && !now_.compare_exchange_weak(now, deadlineNs)) {
		}
	}
	void advanceNs(std::int64_t ns) noexcept { now_.fetch_add(ns); }

private:
	std::atomic<std::int64_t> now_;
};

} // namespace moodcam
