// SteadyClock on std::chrono::steady_clock (CLOCK_MONOTONIC on Linux).
#include "platform/api/clock.hpp"

#include <chrono>
#include <thread>

namespace moodcam {

std::int64_t SteadyClock::nowNs() const noexcept
{
	return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void SteadyClock::sleepUntilNs(std::int64_t deadlineNs) noexcept
{
	const std::int64_t now = nowNs();
	if (deadlineNs > now)
		std::this_thread::sleep_for(std::chrono::nanoseconds(deadlineNs - now));
}

} // namespace moodcam
