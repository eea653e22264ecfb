// Eq. 6: the QP's optimality, the lip pull, the confidence-weighted window and its delay.
#include "core/transform/temporal_transform.hpp"
#include "tests/core/transform/test_bundle.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace moodcam::transform {
namespace {

TEST(TemporalTransform, RefusesBadSettings)
{
	TemporalTransform t;
	TemporalSettings s;
	s.windowRadius = kMaxWindowRadius + 1;
	EXPECT_FALSE(t.configure(test::randomLipBasis(), s));
	s.windowRadius = 1;
	s.lipWeight = -1.0f;
	EXPECT_FALSE(t.configure(test::randomLipBasis(), s));
	s.lipWeight = 1000.0f;
	s.correctionSmoothing = -0.5f;
	const Status negative = t.configure(test::randomLipBasis(), s);
	ASSERT_FALSE(negative);
	EXPECT_NE(negative.message().find("correction smoothing"), std::string::npos);
	s.correctionSmoothing = 10.0f;
	LipBasis b = test::randomLipBasis();
	b(3, 7) = std::nanf("");
	const Status bad = t.configure(b, s);
	ASSERT_FALSE(bad);
	EXPECT_NE(bad.message().find("non-finite"), std::string::npos);
}

TEST(TemporalTransform, SolutionMeetsTheKktConditionsAndHoldsTheMouthsOpenings)
{
	TemporalTransform t;
	TemporalSettings s;
	const LipBasis basis = test::randomLipBasis();
	ASSERT_TRUE(t.configure(basis, s));
	using Mat = Eigen::Matrix<double, 53, 53>;
	using Vec = Eigen::Matrix<double, 53, 1>;
	// The lip term's rows: inner opening (key vertex 62's y minus 66's), outer (51's minus 57's).
	Eigen::Matrix<double, 2, 53> b;
	b.row(0) = (basis.row(4) - basis.row(7)).cast<double>();
	b.row(1) = (basis.row(1) - basis.row(10)).cast<double>();
	const double beta = s.correctionSmoothing;
	ASSERT_GT(beta, 0.0) << "the shipped settings smooth the correction";
	const Mat h = (1.0 + beta) * Mat::Identity() + 1000.0 * b.transpose() * b;
	std::mt19937 rng(9);
	float before = 0.0f, after = 0.0f, offsetMiss = 0.0f;
	for (int trial = 0; trial < 100; ++trial) {
		const ExpressionVector mapped = test::randomExpression(rng, 1.0f), tracked = test::randomExpression(rng);
		const ExpressionVector previous = 0.2f * (test::randomExpression(rng) - test::randomExpression(rng));
		// Every other trial the target opens the mouth by its own 0..0.3 cm.
		const Eigen::Vector2f opening =
			trial % 2 ? Eigen::Vector2f(0.003f * (trial % 100), 0.002f * (trial % 100)) : Eigen::Vector2f::Zero();
		ExpressionVector out = ExpressionVector::Zero();
		const fit::BoxQpResult r = t.solve(mapped, tracked, previous, out, opening);
		EXPECT_TRUE(r.converged) << r.iterations << " iterations";
		const Vec g = (1.0 + beta) * mapped.cast<double>() + beta * previous.cast<double>() +
			      1000.0 * b.transpose() * (b * tracked.cast<double>() + opening.cast<double>());
		const Vec x = out.cast<double>();
		const double violation = fit::kktViolation<53, double>(h, g, Vec::Zero(), Vec::Ones(), x);
		EXPECT_LE(violation, 1e-4 * h.diagonal().maxCoeff());
		const auto was = t.openingDifference(mapped, tracked), now = t.openingDifference(out, tracked);
		before += std::fabs(was[0]) + std::fabs(was[1]);
		offsetMiss += std::fabs(now[0] - opening(0)) + std::fabs(now[1] - opening(1));
		if (trial % 2 == 0)
			after += std::fabs(now[0]) + std::fabs(now[1]);
	}
	// 2 openings against 53 free weights: the QP nearly always holds the tracked ones (plus the
	// target's own opening where it has one).
	EXPECT_LT(after / 100.0f, 0.002f); // cm
	EXPECT_LT(offsetMiss / 200.0f, 0.002f);
	EXPECT_GT(before / 200.0f, 0.1f);
}

TEST(TemporalTransform, WithoutLipTermItIsTheClampedWindowMean)
{
	TemporalTransform t;
	TemporalSettings s;
	s.lipWeight = 0.0f;
	s.correctionSmoothing = 0.0f; // Eq. 6 alone: the clamp's correction is not carried on
	ASSERT_TRUE(t.configure(test::randomLipBasis(), s));
	std::mt19937 rng(2);
	ExpressionVector m[4], v[4], out, source;
	for (int i = 0; i < 4; ++i)
		m[i] = test::randomExpression(rng, 1.4f), v[i] = test::randomExpression(rng);
	// One frame late: nothing after the first frame.
	EXPECT_FALSE(t.push(v[0], m[0], 1.0f, out, source));
	ASSERT_TRUE(t.push(v[1], m[1], 1.0f, out, source)); // frame 0: window {0, 1}
	EXPECT_EQ(source, v[0]);
	EXPECT_LT((out - ((m[0] + m[1]) / 2).cwiseMin(1.0f)).cwiseAbs().maxCoeff(), 1e-5f);
	ASSERT_TRUE(t.push(v[2], m[2], 3.0f, out, source)); // frame 1: {0, 1, 2}, frame 2 counted 3×
	EXPECT_EQ(source, v[1]);
	EXPECT_LT((out - ((m[0] + m[1] + 3 * m[2]) / 5).cwiseMin(1.0f)).cwiseAbs().maxCoeff(), 1e-5f);
	ASSERT_TRUE(t.push(v[3], m[3], 0.0f, out, source)); // frame 2: {1, 2, 3}, frame 3 not at all
	EXPECT_LT((out - ((m[1] + 3 * m[2]) / 4).cwiseMin(1.0f)).cwiseAbs().maxCoeff(), 1e-5f);
	t.reset();
	EXPECT_FALSE(t.push(v[0], m[0], 1.0f, out, source));
}

// The smoothing term alone (no lips, inside the box): v* = ṽ + β/(1 + β) · c_{t−1}, and push()
// carries each frame's correction v* − ṽ to the next, so a correction decays instead of hopping.
TEST(TemporalTransform, CorrectionSmoothingCarriesThePreviousCorrection)
{
	TemporalTransform t;
	TemporalSettings s;
	s.windowRadius = 0;
	s.lipWeight = 0.0f;
	s.correctionSmoothing = 3.0f;
	ASSERT_TRUE(t.configure(test::randomLipBasis(), s));
	std::mt19937 rng(4);
	const ExpressionVector m = 0.3f * ExpressionVector::Ones() + 0.2f * test::randomExpression(rng);
	const ExpressionVector previous = 0.1f * (test::randomExpression(rng) - test::randomExpression(rng));
	ExpressionVector out = ExpressionVector::Zero();
	t.solve(m, test::randomExpression(rng), previous, out);
	EXPECT_LT((out - (m + 0.75f * previous)).cwiseAbs().maxCoeff(), 1e-5f);

	// A clamped frame leaves a correction (1 − 1.4 on shape 0) that fades over the next frames.
	ExpressionVector high = m, source;
	high(0) = 1.4f;
	ASSERT_TRUE(t.push(m, high, 1.0f, out, source));
	EXPECT_FLOAT_EQ(out(0), 1.0f);
	float expected = -0.4f;
	for (int i = 0; i < 3; ++i) {
		ASSERT_TRUE(t.push(m, m, 1.0f, out, source));
		expected *= 0.75f;
		EXPECT_NEAR(out(0), m(0) + expected, 1e-5f) << "frame " << i + 1;
	}
	t.reset();
	ASSERT_TRUE(t.push(m, m, 1.0f, out, source));
	EXPECT_LT((out - m).cwiseAbs().maxCoeff(), 1e-5f) << "reset forgets the correction";
}

TEST(TemporalTransform, WindowRadiusZeroHasNoDelayAndSmoothsNothing)
{
	TemporalTransform t;
	TemporalSettings s;
	s.windowRadius = 0;
	s.lipWeight = 0.0f;
	ASSERT_TRUE(t.configure(test::randomLipBasis(), s));
	EXPECT_EQ(t.delayFrames(), 0);
	std::mt19937 rng(5);
	ExpressionVector out, source;
	const ExpressionVector m = test::randomExpression(rng), v = test::randomExpression(rng);
	ASSERT_TRUE(t.push(v, m, 0.2f, out, source));
	EXPECT_LT((out - m).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(TemporalTransform, PinnedShapesFollowTheSource)
{
	TemporalTransform t;
	TemporalSettings s;
	s.followSource[12] = s.followSource[13] = true;
	ASSERT_TRUE(t.configure(test::randomLipBasis(), s));
	std::mt19937 rng(6);
	ExpressionVector out = ExpressionVector::Zero();
	const ExpressionVector m = test::randomExpression(rng), v = test::randomExpression(rng);
	t.solve(m, v, ExpressionVector::Zero(), out);
	EXPECT_EQ(out(12), v(12));
	EXPECT_EQ(out(13), v(13));
	EXPECT_NE(out(14), v(14));
}

} // namespace
} // namespace moodcam::transform
