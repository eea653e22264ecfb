// The smoothing the tracker ships with: a still face stops jittering, a fast mouth does not lag.
#include "core/face/face_tracker.hpp"
#include "core/face/one_euro_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace moodcam {
namespace {

constexpr float kFps = 30.0f, kDt = 1.0f / kFps;
constexpr float kIodPx = 60.0f; // a face about 150 px wide

// The tracker's settings, in pixels for a face of kIodPx (as FaceTracker::smooth scales them).
OneEuroSettings shipped()
{
	OneEuroSettings s = FaceTrackerSettings {}.smoothing;
	s.beta /= kIodPx;
	return s;
}

double stddev(const std::vector<float> &v, std::size_t from)
{
	double m = 0, q = 0;
	for (std::size_t i = from; i < v.size(); ++i)
		m += v[i];
	m /= static_cast<double>(v.size() - from);
	for (std::size_t i = from; i < v.size(); ++i)
		q += (v[i] - m) * (v[i] - m);
	return std::sqrt(q / static_cast<double>(v.size() - from));
}

TEST(OneEuroFilter, FirstSampleAndBadTimeStepPassThrough)
{
	OneEuroFilter f;
	EXPECT_EQ(f.filter(5.0f, kDt, shipped()), 5.0f);
	EXPECT_NE(f.filter(9.0f, kDt, shipped()), 9.0f);
	f.reset();
	EXPECT_EQ(f.filter(9.0f, kDt, shipped()), 9.0f);
	EXPECT_EQ(f.filter(3.0f, 0.0f, shipped()), 3.0f); // a repeated timestamp restarts, never divides by zero
}

TEST(OneEuroFilter, StillFaceKeepsUnderFortyPercentOfItsJitter)
{
	// Landmark noise of a still face: σ = 1 % of the inter-ocular distance per frame.
	std::mt19937 rng(3);
	std::normal_distribution<float> noise(0.0f, 0.01f * kIodPx);
	OneEuroFilter f;
	std::vector<float> in, out;
	for (int i = 0; i < 300; ++i) {
		in.push_back(100.0f + noise(rng));
		out.push_back(f.filter(in.back(), kDt, shipped()));
	}
	const double ratio = stddev(out, 30) / stddev(in, 30);
	std::printf("still face: jitter kept %.0f %%\n", 100 * ratio);
	EXPECT_LT(ratio, 0.40);
}

TEST(OneEuroFilter, FastMouthKeepsItsAmplitudeWithinAFrame)
{
	// Speech: the lower lip opening and closing at 4 Hz by 30 % of the inter-ocular distance.
	const float amp = 0.3f * kIodPx, hz = 4.0f;
	OneEuroFilter f;
	std::vector<float> in, out;
	for (int i = 0; i < 300; ++i) {
		in.push_back(200.0f + amp * std::sin(6.2831853f * hz * i * kDt));
		out.push_back(f.filter(in.back(), kDt, shipped()));
	}
	// Lag: the shift (in frames) that best aligns output with input.
	int bestLag = 0;
	double best = 1e30;
	for (int lag = 0; lag <= 5; ++lag) {
		double e = 0;
		for (int i = 60; i < 300; ++i)
			e += std::pow(out[i] - in[i - lag], 2);
		if (e < best)
			best = e, bestLag = lag;
	}
	const double kept = stddev(out, 60) / stddev(in, 60);
	std::printf("4 Hz mouth: lag %d frame(s), amplitude kept %.0f %%\n", bestLag, 100 * kept);
	EXPECT_LE(bestLag, 1);
	EXPECT_GT(kept, 0.85);
}

TEST(OneEuroFilter, StepSettlesWithinThreeFrames)
{
	// The mouth snapping open by half an inter-ocular distance.
	OneEuroFilter f;
	for (int i = 0; i < 30; ++i)
		f.filter(0.0f, kDt, shipped());
	float y = 0.0f;
	for (int i = 0; i < 3; ++i)
		y = f.filter(0.5f * kIodPx, kDt, shipped());
	EXPECT_GT(y, 0.8f * 0.5f * kIodPx);
}

} // namespace
} // namespace moodcam
