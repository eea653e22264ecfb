// Durations of something (a stage, a frame's latency) over a whole run, for medians and
// percentiles: the last N exactly, and all of them in a histogram of 1/16-octave bins.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace moodcam {

struct DurationSummary {
	std::uint64_t count = 0; // all samples ever added
	double medianMs = 0.0;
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
		if (ns > maxNs_)
			maxNs_ = ns;
		++bins_[bin(ns)];
	}
	std::uint64_t count() const noexcept { return count_; }

	// The whole run: the max exact; the median and p99 exact while the run fits the window, then
	// from the histogram (a bin's upper edge: at most 1/16 high). Allocation-free.
	DurationSummary summarize() const noexcept;
	// The last kWindow samples only (median, nearest-rank p99, max), for what is happening now.
	// Sorts a copy into scratch: allocation-free, but O(n log n); for reports, not every frame.
	DurationSummary summarizeWindow(std::array<std::int64_t, kWindow> &scratch) const noexcept;

private:
	// Bins of 1/16 octave from 2^10 ns (1 µs) to 2^37 ns (137 s); bin 0 holds what is shorter.
	static constexpr int kFirstOctave = 10, kLastOctave = 36, kSteps = 16;
	static constexpr std::size_t kBins = (kLastOctave - kFirstOctave + 1) * kSteps + 1;
	static std::size_t bin(std::int64_t ns) noexcept
	{
		if (ns < (std::int64_t { 1 } << kFirstOctave))
			return 0;
		const auto v = static_cast<std::uint64_t>(ns);
		const int octave = std::min(kLastOctave, static_cast<int>(std::bit_width(v)) - 1);
		const auto step = octave == kLastOctave && (v >> octave) > 1 ? kSteps - 1 : static_cast<int>((v >> (octave - 4)) & 15);
		return 1 + static_cast<std::size_t>((octave - kFirstOctave) * kSteps + step);
	}
	static double binUpperNs(std::size_t b) noexcept;
	double percentileNs(double fraction) const noexcept; // from the histogram
	// The window's samples sorted into out (n of them).
	std::size_t sortedWindow(std::int64_t *out) const noexcept;

	std::array<std::int64_t, kWindow> samples_ {};
	std::array<std::uint32_t, kBins> bins_ {};
	std::uint64_t count_ = 0;
	std::int64_t maxNs_ = 0;
};

} // namespace moodcam
