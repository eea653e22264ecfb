// Window and whole-run statistics for durations.
#include "core/pipeline/duration_series.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam {

namespace {

constexpr double kNsPerMs = 1e6;

// Median and nearest-rank p99 of n sorted samples, and their max.
DurationSummary ofSorted(const std::int64_t *sorted, std::size_t n, std::uint64_t count) noexcept
{
	DurationSummary s;
	s.count = count;
	if (n == 0)
		return s;
	const std::size_t mid = n / 2;
	const double median =
		n % 2 ? static_cast<double>(sorted[mid]) : 0.5 * (static_cast<double>(sorted[mid - 1]) + static_cast<double>(sorted[mid]));
	// Nearest-rank percentile: the smallest sample with at least 99% of samples at or below it.
	const std::size_t rank = (99 * n + 99) / 100;
	s.medianMs = median / kNsPerMs;
	s.p99Ms = static_cast<double>(sorted[rank - 1]) / kNsPerMs;
	s.maxMs = static_cast<double>(sorted[n - 1]) / kNsPerMs;
	return s;
}

} // namespace

std::size_t DurationSeries::sortedWindow(std::int64_t *out) const noexcept
{
	const std::size_t n = count_ < kWindow ? static_cast<std::size_t>(count_) : kWindow;
	std::copy(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n), out);
	std::sort(out, out + n);
	return n;
}

DurationSummary DurationSeries::summarizeWindow(std::array<std::int64_t, kWindow> &scratch) const noexcept
{
	return ofSorted(scratch.data(), sortedWindow(scratch.data()), count_);
}

double DurationSeries::binUpperNs(std::size_t b) noexcept
{
	if (b == 0)
		return static_cast<double>(std::int64_t { 1 } << kFirstOctave);
	const std::size_t octave = kFirstOctave + (b - 1) / kSteps, step = (b - 1) % kSteps;
	return std::ldexp(static_cast<double>(kSteps + step + 1), static_cast<int>(octave) - 4);
}

double DurationSeries::percentileNs(double fraction) const noexcept
{
	const auto rank = static_cast<std::uint64_t>(std::ceil(fraction * static_cast<double>(count_)));
	std::uint64_t seen = 0;
	for (std::size_t b = 0; b < kBins; ++b) {
		seen += bins_[b];
		if (seen >= std::max<std::uint64_t>(rank, 1))
			return std::min(binUpperNs(b), static_cast<double>(maxNs_));
	}
	return static_cast<double>(maxNs_);
}

DurationSummary DurationSeries::summarize() const noexcept
{
	if (count_ <= kWindow) { // all of it is in the window: exact
		std::array<std::int64_t, kWindow> sorted;
		return ofSorted(sorted.data(), sortedWindow(sorted.data()), count_);
	}
	DurationSummary s;
	s.count = count_;
	s.medianMs = percentileNs(0.5) / kNsPerMs;
	s.p99Ms = percentileNs(0.99) / kNsPerMs;
	s.maxMs = static_cast<double>(maxNs_) / kNsPerMs;
	return s;
}

} // namespace moodcam
