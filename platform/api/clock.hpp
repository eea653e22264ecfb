// The system clock behind the core Clock interface.
#pragma once

#include "core/base/clock.hpp"

namespace moodcam {

// CLOCK_MONOTONIC time; sleepUntilNs() really sleeps.
class SteadyClock final : public Clock
{
public:
	std::int64_t nowNs() const noexcept override;
	void sleepUntilNs(std::int64_t deadlineNs) noexcept override;
};

} // namespace moodcam
