// The clock interface: the frame loop and stages read time only through it, so tests can drive time.
#pragma once

#include <cstdint>

namespace moodcam {

class Clock
{
public:
	virtual ~Clock() = default;
	// Monotonic nanoseconds since an arbitrary origin.
	virtual std::int64_t nowNs() const noexcept = 0;
	// Blocks (or, for a manual clock, advances) until nowNs() >= deadlineNs.
	virtual void sleepUntilNs(std::int64_t deadlineNs) noexcept = 0;
};

} // namespace moodcam
