// The last N durations of something (a stage, a frame's latency), for medians and percentiles.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace moodcam {

struct DurationSummary {
	std::uint64_t count = 0; // all samples ever added
	double medianMs = 0.0; // over the window
	double p99Ms = 0.0;
	double maxMs = 0.0;
};

class DurationSeries
{
public:
	static constexpr std::size_t kWindow = 4096;

	// Allocation-free; one writer thread at a time.
	void add(std::int64_t ns) noexcept
	{
		samples_[static_cast<std::size_t>(count_ % kWindow)] = ns;
		++count_;
	}
	std::uint64_t count() const noexcept { return count_; }

	// Median, p99 (nearest rank) and max of the window. Sorts a copy into scratch: allocation-free,
	// but O(n log n); for reports, not for every frame.
	DurationSummary summarize(std::array<std::int64_t, kWindow> &scratch) const noexcept;
	// Same, with its own scratch on the heap: for exit reports and tests.
	DurationSummary summarize() const;

private:
	std::array<std::int64_t, kWindow> samples_ {};
	std::uint64_t count_ = 0;
};

} // namespace moodcam
