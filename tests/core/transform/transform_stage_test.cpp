// The "transform" stage in a frame sequence: delay, pose hand-over, ramps, intensity, no allocations.
#include "core/transform/transform_stage.hpp"
#include "tests/core/transform/test_bundle.hpp"
#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

namespace moodcam::transform {
namespace {

std::unique_ptr<TransformStage> makeStage(const std::atomic<Expression> *target = nullptr, float lipWeight = 1000.0f)
{
	auto mapper = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }), nn::bestKernels());
	EXPECT_TRUE(mapper) << mapper.status().message();
	TransformStageSettings s;
	s.target = target;
	s.temporal.lipWeight = lipWeight;
	return std::make_unique<TransformStage>(std::make_unique<ExpressionMapper>(std::move(*mapper)), test::randomLipBasis(), s);
}

PipelineSettings settings(Expression target, float intensity = 1.0f)
{
	PipelineSettings p;
	p.width = 640;
	p.height = 480;
	p.fps = 30.0;
	p.target = target;
	p.intensity = intensity;
	return p;
}

FrameContext fitted(const ExpressionVector &v, float tx)
{
	FrameContext ctx;
	ctx.fit.valid = true;
	ctx.fit.expression = v;
	ctx.fit.translation = { tx, 0.0f, 60.0f };
	ctx.fit.focalPx = 600.0f;
	return ctx;
}

TEST(TransformStage, HandsOnTheDelayedFramesPoseAndCountsFrames)
{
	auto stage = makeStage();
	ASSERT_TRUE(stage->configure(settings(Expression::Happy)));
	std::mt19937 rng(1);
	FrameContext a = fitted(test::randomExpression(rng), 1.0f);
	stage->process(a);
	EXPECT_FALSE(a.transform.valid);
	EXPECT_FALSE(a.effectApplied);
	FrameContext b = fitted(test::randomExpression(rng), 2.0f);
	stage->process(b);
	ASSERT_TRUE(b.transform.valid);
	EXPECT_EQ(b.transform.delayFrames, 1);
	EXPECT_EQ(b.transform.translation.x(), 1.0f); // frame a's pose
	EXPECT_EQ(b.transform.source, a.fit.expression);
	EXPECT_EQ(b.transform.target, Expression::Happy);
	EXPECT_TRUE((b.transform.expression.array() >= 0.0f).all() && (b.transform.expression.array() <= 1.0f).all());
	EXPECT_GT((b.transform.expression - a.fit.expression).cwiseAbs().maxCoeff(), 0.05f);
	FrameContext c = fitted(test::randomExpression(rng), 3.0f);
	stage->process(c);
	EXPECT_EQ(c.transform.translation.x(), 2.0f);

	// A lost face empties the window: the next face starts over.
	FrameContext lost;
	stage->process(lost);
	EXPECT_FALSE(lost.transform.valid);
	FrameContext d = fitted(test::randomExpression(rng), 4.0f);
	stage->process(d);
	EXPECT_FALSE(d.transform.valid);
	StageCounter counters[4];
	ASSERT_EQ(stage->counters(counters, 4), 3);
	EXPECT_STREQ(counters[0].name, "transformed");
	EXPECT_EQ(counters[0].value, 2);
	EXPECT_EQ(counters[1].value, 0);
}

TEST(TransformStage, ZeroIntensityKeepsTheUsersExpression)
{
	auto stage = makeStage();
	ASSERT_TRUE(stage->configure(settings(Expression::Happy, 0.0f)));
	std::mt19937 rng(2);
	ExpressionVector prev = test::randomExpression(rng);
	FrameContext first = fitted(prev, 0.0f);
	stage->process(first);
	for (int i = 0; i < 5; ++i) {
		FrameContext ctx = fitted(prev, 0.0f); // a still face: the window mean is the face itself
		stage->process(ctx);
		ASSERT_TRUE(ctx.transform.valid);
		EXPECT_LT((ctx.transform.expression - prev).cwiseAbs().maxCoeff(), 1e-3f);
	}
}

TEST(TransformStage, ANewTargetRampsInOverTheTransition)
{
	std::atomic<Expression> target { Expression::Neutral };
	auto stage = makeStage(&target, 0.0f);
	ASSERT_TRUE(stage->configure(settings(Expression::Neutral)));
	std::mt19937 rng(3);
	const ExpressionVector v = test::randomExpression(rng);
	std::vector<float> ramps, distance;
	for (int i = 0; i < 16; ++i) {
		if (i == 3)
			target.store(Expression::Sad);
		FrameContext ctx = fitted(v, 0.0f);
		stage->process(ctx);
		if (ctx.transform.valid) {
			ramps.push_back(ctx.transform.ramp);
			distance.push_back((ctx.transform.expression - v).norm());
		}
	}
	// 300 ms at 30 fps: 9 frames from the switch to the full mapping, monotonic, no jump.
	ASSERT_EQ(ramps.size(), 15u);
	EXPECT_EQ(ramps[1], 1.0f);
	EXPECT_NEAR(ramps[2], 1.0f / 9.0f, 1e-5f);
	EXPECT_NEAR(ramps[10], 1.0f, 1e-5f);
	EXPECT_LT(distance[1], 1e-4f); // still neutral → neutral: the face itself
	for (std::size_t i = 2; i < 11; ++i)
		EXPECT_GE(distance[i] + 1e-4f, distance[i - 1]);
	EXPECT_GT(distance.back(), 0.1f);
	EXPECT_LT(distance[3] - distance[2], 0.5f * distance.back());
}

TEST(TransformStage, RefusesAnUntrainedTargetAtConfigure)
{
	auto stage = makeStage();
	const Status s = stage->configure(settings(Expression::Fearful));
	EXPECT_FALSE(s);
	EXPECT_NE(s.message().find("expression 'fearful'"), std::string::npos) << s.message();
	EXPECT_NE(s.message().find("neutral, happy, sad"), std::string::npos) << s.message();
}

// Chosen at run time (a button map may name one): the face is left as it is, and counted.
TEST(TransformStage, AnUntrainedTargetIsCountedAndLeavesTheFace)
{
	std::atomic<Expression> target { Expression::Surprised };
	auto stage = makeStage(&target, 0.0f);
	PipelineSettings p = settings(Expression::Happy);
	p.fps = 1.0; // the change of target takes effect at once (a transition shorter than a frame)
	ASSERT_TRUE(stage->configure(p));
	std::mt19937 rng(4);
	const ExpressionVector v = test::randomExpression(rng);
	for (int i = 0; i < 3; ++i) {
		FrameContext ctx = fitted(v, 0.0f);
		stage->process(ctx);
		if (i > 0) {
			EXPECT_LT((ctx.transform.expression - v).cwiseAbs().maxCoeff(), 1e-4f);
		}
	}
	StageCounter counters[2];
	stage->counters(counters, 2);
	EXPECT_EQ(counters[1].value, 3);
}

// A neutral-domain user who smiles is mapped from happy: F_happy first, then the target's G, by as
// much as the smile is past smileFrom (wholly from smileFull).
TEST(TransformStage, ASmilingUserIsRelayedThroughHappy)
{
	auto mapper = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }), nn::bestKernels());
	ASSERT_TRUE(mapper) << mapper.status().message();
	ExpressionMapper reference = *mapper;
	TransformStageSettings s;
	s.temporal.lipWeight = 0.0f; // v* is the mapping itself
	s.gain[static_cast<int>(Expression::Sad)] = 1.0f;
	s.smileShapes = { 0, 1 };
	TransformStage stage(std::make_unique<ExpressionMapper>(std::move(*mapper)), test::randomLipBasis(), s);
	ASSERT_TRUE(stage.configure(settings(Expression::Sad)));
	std::mt19937 rng(5);
	const ExpressionVector base = test::randomExpression(rng);
	const auto mappedFor = [&](float smile) {
		ExpressionVector v = base;
		v(0) = v(1) = smile;
		FrameContext ctx;
		for (int f = 0; f < 4; ++f) { // the window filled with the same frame
			ctx = fitted(v, 0.0f);
			stage.process(ctx);
		}
		EXPECT_TRUE(ctx.transform.valid);
		ExpressionVector fromNeutral, fromHappy;
		float c = 0.0f;
		EXPECT_TRUE(reference.map(Expression::Neutral, Expression::Sad, v, fromNeutral, c));
		EXPECT_TRUE(reference.map(Expression::Happy, Expression::Sad, v, fromHappy, c));
		return std::array<float, 2> { (ctx.transform.expression - fromNeutral).cwiseAbs().maxCoeff(),
					      (ctx.transform.expression - fromHappy).cwiseAbs().maxCoeff() };
	};
	const auto still = mappedFor(0.1f);
	EXPECT_LT(still[0], 2e-3f); // no smile: from neutral
	EXPECT_GT(still[1], 0.05f);
	const auto smiling = mappedFor(0.5f);
	EXPECT_LT(smiling[1], 2e-3f); // a full smile: from happy
	EXPECT_GT(smiling[0], 0.05f);
	const auto half = mappedFor(0.25f); // halfway: between the two
	EXPECT_GT(half[0], 0.01f);
	EXPECT_GT(half[1], 0.01f);
	StageCounter counters[4];
	ASSERT_EQ(stage.counters(counters, 4), 3);
	EXPECT_STREQ(counters[2].name, "relayed");
	EXPECT_EQ(counters[2].value, 8); // the smiling frames, the half smile's with them
}

TEST(TransformStage, AGainTakesTheTargetPastTheMapsChange)
{
	// A still face, no lip term: v* is the mapping itself, clipped to the box. At gain 2 it is
	// v + 2 (G(v) − v), clipped to 0..2, and weights past 1 come out where the change is large.
	auto run = [](float gain, const ExpressionVector &v, int ungained = -1) {
		auto mapper = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }), nn::bestKernels());
		TransformStageSettings s;
		s.temporal.lipWeight = 0.0f;
		s.temporal.correctionSmoothing = 0.0f;
		s.gain[static_cast<int>(Expression::Sad)] = gain;
		if (ungained >= 0)
			s.ungained[ungained] = true;
		TransformStage stage(std::make_unique<ExpressionMapper>(std::move(*mapper)), test::randomLipBasis(), s);
		EXPECT_TRUE(stage.configure(settings(Expression::Sad)));
		ExpressionVector out = ExpressionVector::Constant(-1.0f);
		for (int i = 0; i < 4; ++i) {
			FrameContext ctx = fitted(v, 0.0f);
			stage.process(ctx);
			if (ctx.transform.valid)
				out = ctx.transform.expression;
		}
		return out;
	};
	std::mt19937 rng(7);
	const ExpressionVector v = 0.3f * test::randomExpression(rng);
	const ExpressionVector once = run(1.0f, v), twice = run(2.0f, v);
	ASSERT_TRUE((once.array() >= 0.0f).all() && (once.array() <= 1.0f).all());
	const ExpressionVector expected = (v + 2.0f * (once - v)).cwiseMax(0.0f).cwiseMin(2.0f);
	EXPECT_LT((twice - expected).cwiseAbs().maxCoeff(), 2e-3f);
	EXPECT_GT((twice - v).norm(), 1.5f * (once - v).norm());
	// A shape the gain leaves alone keeps the maps' change; the others are taken as far as before.
	int moved = 0;
	for (int j = 1; j < fit::kNumExpressions; ++j)
		if (std::fabs(once(j) - v(j)) > std::fabs(once(moved) - v(moved)))
			moved = j;
	ExpressionVector kept = run(2.0f, v, moved);
	EXPECT_GT(std::fabs(twice(moved) - once(moved)), 0.05f);
	EXPECT_NEAR(kept(moved), once(moved), 2e-3f);
	kept(moved) = twice(moved);
	EXPECT_LT((kept - twice).cwiseAbs().maxCoeff(), 2e-3f);
}

TEST(TransformStage, AnOpeningGainOpensTheTargetsMouthWiderThanItsOwn)
{
	// The lip term holds the user's opening plus the target's own at rest; the opening gain scales
	// the target's own part.
	const nn::ModelFile bundle = test::randomBundle({ Expression::Happy, Expression::Sad });
	auto reference = ExpressionMapper::load(bundle, nn::bestKernels());
	ASSERT_TRUE(reference);
	// A random lip basis under which one of the targets opens the mouth at rest.
	TemporalTransform lips;
	Expression target = Expression::Happy;
	unsigned seed = 0;
	float best = 0.0f;
	for (unsigned k = 1; k < 40 && best < 0.05f; ++k) {
		ASSERT_TRUE(lips.configure(test::randomLipBasis(k), TemporalSettings {}));
		for (Expression e : { Expression::Happy, Expression::Sad }) {
			ExpressionVector rest;
			float c = 0.0f;
			ASSERT_TRUE(reference->map(Expression::Neutral, e, ExpressionVector::Zero(), rest, c));
			if (lips.openings(rest)(0) > best)
				best = lips.openings(rest)(0), target = e, seed = k;
		}
	}
	ASSERT_GT(best, 0.05f) << "a target that opens the mouth at rest";
	ASSERT_TRUE(lips.configure(test::randomLipBasis(seed), TemporalSettings {}));
	auto opened = [&](float openingGain) {
		auto mapper = ExpressionMapper::load(bundle, nn::bestKernels());
		TransformStageSettings s;
		s.gain.fill(1.0f);
		s.openingGain[static_cast<int>(target)] = openingGain;
		TransformStage stage(std::make_unique<ExpressionMapper>(std::move(*mapper)), test::randomLipBasis(seed), s);
		EXPECT_TRUE(stage.configure(settings(target)));
		float opening = 0.0f;
		for (int i = 0; i < 4; ++i) {
			FrameContext ctx = fitted(ExpressionVector::Zero(), 0.0f);
			stage.process(ctx);
			if (ctx.transform.valid)
				opening = lips.openings(ctx.transform.expression)(0);
		}
		return opening;
	};
	const float once = opened(1.0f), wider = opened(1.5f);
	EXPECT_NEAR(once, best, 0.1f * best);
	EXPECT_NEAR(wider, 1.5f * once, 0.1f * once);
}

TEST(TransformStage, TheShippedGainsTakeSadAndAngryFurther)
{
	const TransformStageSettings s;
	const auto at = [](const auto &a, Expression e) { return a[static_cast<int>(e)]; };
	EXPECT_EQ(at(s.gain, Expression::Sad), 2.0f);
	EXPECT_EQ(at(s.gain, Expression::Angry), 2.0f);
	EXPECT_EQ(at(s.openingGain, Expression::Angry), 1.6f);
	EXPECT_EQ(at(s.openingGain, Expression::Surprised), 1.4f);
	for (Expression e : { Expression::Neutral, Expression::Happy, Expression::Surprised })
		EXPECT_EQ(at(s.gain, e), 1.0f) << expressionName(e);
	for (Expression e : { Expression::Neutral, Expression::Happy, Expression::Sad })
		EXPECT_EQ(at(s.openingGain, e), 1.0f) << expressionName(e);
}

TEST(TransformStage, TheGainLeavesTheSquintsAndTheEyesFollowTheUser)
{
	fit::FaceModel model;
	for (int j = 0; j < fit::kNumExpressions; ++j)
		model.expressionNames[j] = "jawOpen";
	model.expressionNames[3] = "eyeSquint_L";
	model.expressionNames[5] = "cheekSquint_R";
	model.expressionNames[7] = "eyeBlink_L";
	model.expressionNames[9] = "eyeLookUp_R";
	model.expressionNames[11] = "eyeWide_L";
	const auto squints = squintShapes(model), eyes = eyeMovementShapes(model);
	for (int j = 0; j < fit::kNumExpressions; ++j) {
		EXPECT_EQ(squints[j], j == 3 || j == 5) << j;
		EXPECT_EQ(eyes[j], j == 7 || j == 9) << j;
	}
}

TEST(TransformStage, RefusesBadSettings)
{
	auto stage = makeStage();
	EXPECT_FALSE(stage->configure(settings(Expression::Happy, 1.5f)));
	TransformStageSettings s;
	s.source = Expression::Fearful;
	auto mapper = ExpressionMapper::load(test::randomBundle({ Expression::Happy }), nn::bestKernels());
	TransformStage other(std::make_unique<ExpressionMapper>(std::move(*mapper)), test::randomLipBasis(), s);
	const Status bad = other.configure(settings(Expression::Happy));
	ASSERT_FALSE(bad);
	EXPECT_NE(bad.message().find("'fearful' has no trained mapping"), std::string::npos) << bad.message();
	TransformStageSettings tooFar;
	tooFar.gain[static_cast<int>(Expression::Sad)] = 4.0f;
	auto sad = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }), nn::bestKernels());
	TransformStage far(std::make_unique<ExpressionMapper>(std::move(*sad)), test::randomLipBasis(), tooFar);
	const Status gain = far.configure(settings(Expression::Happy));
	ASSERT_FALSE(gain);
	EXPECT_NE(gain.message().find("transform gain for 'sad' is 4"), std::string::npos) << gain.message();
}

TEST(TransformStage, AllocatesNothingPerFrame)
{
	std::atomic<Expression> target { Expression::Happy };
	auto stage = makeStage(&target);
	ASSERT_TRUE(stage->configure(settings(Expression::Happy)));
	std::mt19937 rng(5);
	std::vector<FrameContext> frames;
	for (int i = 0; i < 200; ++i)
		frames.push_back(fitted(test::randomExpression(rng), 0.0f));
	const long before = moodcam::test::allocationCount();
	for (int i = 0; i < 200; ++i) {
		if (i == 50)
			target.store(Expression::Sad);
		if (i == 120)
			frames[i].fit.valid = false;
		stage->process(frames[i]);
	}
	EXPECT_EQ(moodcam::test::allocationCount() - before, 0);
}

} // namespace
} // namespace moodcam::transform
