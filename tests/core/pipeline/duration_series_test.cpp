// Duration statistics: exact while the run fits the window, the whole run after; the window alone for now.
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

// The --stats of a long run: a slow frame early on still shows, and the percentiles are the
// whole run's (from the histogram, at most a sixteenth high).
TEST(DurationSeries, MaxAndPercentilesCoverTheWholeRun)
{
	DurationSeries s;
	s.add(402'000'000);
	for (int i = 0; i < 100'000; ++i)
		s.add(2'000'000);
	const DurationSummary d = s.summarize();
	EXPECT_EQ(d.count, 100'001u);
	EXPECT_DOUBLE_EQ(d.maxMs, 402.0);
	EXPECT_GE(d.medianMs, 2.0);
	EXPECT_LE(d.medianMs, 2.0 * 17.0 / 16.0);
	EXPECT_GE(d.p99Ms, 2.0);
	EXPECT_LE(d.p99Ms, 2.0 * 17.0 / 16.0);

	DurationSeries spread;
	for (int r = 0; r < 100; ++r)
		for (int i = 1; i <= 100; ++i)
			spread.add(i * 1'000'000); // 1..100 ms, 10,000 samples
	const DurationSummary e = spread.summarize();
	EXPECT_NEAR(e.medianMs, 50.0, 50.0 / 16.0 + 1.0);
	EXPECT_NEAR(e.p99Ms, 99.0, 99.0 / 16.0 + 1.0);
	EXPECT_DOUBLE_EQ(e.maxMs, 100.0);
}

TEST(DurationSeries, TheWindowSummaryIsTheRecentSamples)
{
	DurationSeries s;
	for (std::size_t i = 0; i < DurationSeries::kWindow; ++i)
		s.add(1'000'000'000); // old, slow samples
	for (std::size_t i = 0; i < DurationSeries::kWindow; ++i)
		s.add(2'000'000);
	std::array<std::int64_t, DurationSeries::kWindow> scratch;
	const DurationSummary recent = s.summarizeWindow(scratch);
	EXPECT_EQ(recent.count, 2 * DurationSeries::kWindow);
	EXPECT_DOUBLE_EQ(recent.maxMs, 2.0);
	EXPECT_DOUBLE_EQ(recent.medianMs, 2.0);
	EXPECT_DOUBLE_EQ(s.summarize().maxMs, 1000.0);
}
