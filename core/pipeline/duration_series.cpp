// Window statistics for durations.
#include "core/pipeline/duration_series.hpp"

#include <algorithm>
#include <memory>

namespace moodcam {

DurationSummary DurationSeries::summarize(std::array<std::int64_t, kWindow> &scratch) const noexcept
{
	DurationSummary s;
	s.count = count_;
	const std::size_t n = count_ < kWindow ? static_cast<std::size_t>(count_) : kWindow;
	if (n == 0)
		return s;
	std::copy(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n), scratch.begin());
	std::sort(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(n));
	constexpr double kNsPerMs = 1e6;
	const std::size_t mid = n / 2;
	const double median = n % 2 ? static_cast<double>(scratch[mid])
				    : 0.5 * (static_cast<double>(scratch[mid - 1]) + static_cast<double>(scratch[mid]));
	// Nearest-rank percentile: the smallest sample with at least 99% of samples at or below it.
	const std::size_t rank = (99 * n + 99) / 100;
	s.medianMs = median / kNsPerMs;
	s.p99Ms = static_cast<double>(scratch[rank - 1]) / kNsPerMs;
	s.maxMs = static_cast<double>(scratch[n - 1]) / kNsPerMs;
	return s;
}

DurationSummary DurationSeries::summarize() const
{
	auto scratch = std::make_unique<std::array<std::int64_t, kWindow>>();
	return summarize(*scratch);
}

} // namespace moodcam
