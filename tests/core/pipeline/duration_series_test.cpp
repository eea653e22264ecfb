// Window statistics: median, nearest-rank p99 and the window's wrap-around.
#include "core/pipeline/duration_series.hpp"

#include <gtest/gtest.h>

using namespace moodcam;

TEST(DurationSeries, MedianAndP99OfKnownSamples)
{
	DurationSeries s;
	for (int i = 1; i <= 100; ++i)
		s.add(i * 1'000'000); // 1..100 ms
	const DurationSummary d = s.summarize();
	EXPECT_EQ(d.count, 100u);
	EXPECT_DOUBLE_EQ(d.medianMs, 50.5);
	EXPECT_DOUBLE_EQ(d.p99Ms, 99.0);
	EXPECT_DOUBLE_EQ(d.maxMs, 100.0);
}

TEST(DurationSeries, EmptyIsZero)
{
	const DurationSummary d = DurationSeries {}.summarize();
	EXPECT_EQ(d.count, 0u);
	EXPECT_EQ(d.medianMs, 0.0);
}

TEST(DurationSeries, KeepsOnlyTheLastWindow)
{
	DurationSeries s;
	for (std::size_t i = 0; i < DurationSeries::kWindow; ++i)
		s.add(1'000'000'000); // old, slow samples
	for (std::size_t i = 0; i < DurationSeries::kWindow; ++i)
		s.add(2'000'000);
	const DurationSummary d = s.summarize();
	EXPECT_EQ(d.count, 2 * DurationSeries::kWindow);
	EXPECT_DOUBLE_EQ(d.maxMs, 2.0);
}
