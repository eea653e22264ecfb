// The mapper runs the right networks in the right order (relay through neutral) and refuses bad bundles.
#include "core/transform/expression_mapper.hpp"
#include "tests/core/transform/test_bundle.hpp"

#include <gtest/gtest.h>

namespace moodcam::transform {
namespace {

using test::randomBundle;

ExpressionVector run(nn::MlpS8 &net, const ExpressionVector &v)
{
	ExpressionVector out;
	net.run(v.data(), out.data());
	return out;
}
float run1(nn::MlpS8 &net, const ExpressionVector &v)
{
	float out = 0.0f;
	net.run(v.data(), &out);
	return out;
}
nn::MlpS8 load(const nn::ModelFile &f, const std::string &prefix, int outputs)
{
	return std::move(nn::MlpS8::load(f, prefix, 53, outputs, nn::referenceKernels()).value());
}

TEST(ExpressionMapper, RelaysThroughNeutral)
{
	const nn::ModelFile file = randomBundle({ Expression::Happy, Expression::Sad, Expression::Angry });
	auto mapper = ExpressionMapper::load(file, nn::referenceKernels());
	ASSERT_TRUE(mapper) << mapper.status().message();
	EXPECT_TRUE(mapper->has(Expression::Neutral));
	EXPECT_TRUE(mapper->has(Expression::Sad));
	EXPECT_FALSE(mapper->has(Expression::Surprised));
	nn::MlpS8 gHappy = load(file, "happy.g", 53), dyHappy = load(file, "happy.dy", 1), fSad = load(file, "sad.f", 53),
		  dxSad = load(file, "sad.dx", 1), gAngry = load(file, "angry.g", 53), dyAngry = load(file, "angry.dy", 1);
	std::mt19937 rng(4);
	const ExpressionVector v = test::randomExpression(rng);
	ExpressionVector out;
	float confidence = -1.0f;

	ASSERT_TRUE(mapper->map(Expression::Neutral, Expression::Happy, v, out, confidence));
	const ExpressionVector happy = run(gHappy, v);
	EXPECT_EQ(out, happy);
	EXPECT_EQ(confidence, run1(dyHappy, happy));

	// sad → angry is sad → neutral (F of the sad pair) → angry (G of the angry pair).
	ASSERT_TRUE(mapper->map(Expression::Sad, Expression::Angry, v, out, confidence));
	const ExpressionVector relayed = run(gAngry, run(fSad, v));
	EXPECT_EQ(out, relayed);
	EXPECT_EQ(confidence, run1(dyAngry, relayed));

	// sad → neutral: F alone, judged by the sad pair's D_X.
	ASSERT_TRUE(mapper->map(Expression::Sad, Expression::Neutral, v, out, confidence));
	EXPECT_EQ(out, run(fSad, v));
	EXPECT_EQ(confidence, run1(dxSad, out));

	ASSERT_TRUE(mapper->map(Expression::Happy, Expression::Happy, v, out, confidence));
	EXPECT_EQ(out, v);
	EXPECT_EQ(confidence, 1.0f);

	EXPECT_FALSE(mapper->map(Expression::Neutral, Expression::Surprised, v, out, confidence));
	EXPECT_EQ(out, v);
	EXPECT_EQ(confidence, 0.0f);
}

TEST(ExpressionMapper, LinearBaselineIsEquationSeven)
{
	const nn::ModelFile file = randomBundle({ Expression::Happy, Expression::Sad });
	auto mapper = ExpressionMapper::load(file, nn::referenceKernels());
	ASSERT_TRUE(mapper);
	const ExpressionVector v = ExpressionVector::Constant(0.3f);
	ExpressionVector out;
	ASSERT_TRUE(mapper->mapLinear(Expression::Neutral, Expression::Happy, v, out));
	// Ȳ − X̄ is +0.5 on the happy shape (index 1) only (test_bundle.hpp).
	EXPECT_NEAR(out(1), 0.8f, 1e-6f);
	EXPECT_NEAR(out(0), 0.3f, 1e-6f);
	ASSERT_TRUE(mapper->mapLinear(Expression::Sad, Expression::Happy, v, out));
	EXPECT_NEAR(out(1), 0.8f, 1e-6f);
	EXPECT_NEAR(out(2), 0.0f, 1e-6f); // 0.3 − 0.5, clamped at 0
	EXPECT_FALSE(mapper->mapLinear(Expression::Neutral, Expression::Angry, v, out));
}

// A target's floor: G's output raised to it, directly and relayed; neutral has none; an old
// bundle without one maps as G alone.
TEST(ExpressionMapper, RaisesATargetToItsFloor)
{
	const nn::ModelFile plain = randomBundle({ Expression::Sad, Expression::Angry });
	ExpressionVector floor = ExpressionVector::Zero();
	floor(0) = 1.0f, floor(5) = 0.7f, floor(26) = 0.4f;
	nn::ModelFile withFloor;
	for (const nn::Tensor &t : plain.tensors())
		ASSERT_TRUE(withFloor.add(t.name, t.dtype, t.shape, std::span<const std::byte>(t.data)));
	ASSERT_TRUE(withFloor.add("angry.floor", nn::DType::F32, { 53 }, std::span<const float>(floor.data(), 53)));
	auto floored =
		ExpressionMapper::load(std::move(nn::ModelFile::parse(withFloor.serialize(), "maps.mcm").value()), nn::referenceKernels());
	auto unfloored = ExpressionMapper::load(plain, nn::referenceKernels());
	ASSERT_TRUE(floored) << floored.status().message();
	ASSERT_TRUE(unfloored) << unfloored.status().message();
	nn::MlpS8 dyAngry = load(plain, "angry.dy", 1);
	std::mt19937 rng(5);
	for (int trial = 0; trial < 20; ++trial) {
		const ExpressionVector v = test::randomExpression(rng);
		for (Expression source : { Expression::Neutral, Expression::Sad }) {
			ExpressionVector g, out;
			float gConfidence = 0.0f, confidence = 0.0f;
			ASSERT_TRUE(unfloored->map(source, Expression::Angry, v, g, gConfidence));
			ASSERT_TRUE(floored->map(source, Expression::Angry, v, out, confidence));
			EXPECT_EQ(out, g.cwiseMax(floor));
			EXPECT_EQ(confidence, run1(dyAngry, out)) << "the discriminator judges what goes out";
			ASSERT_TRUE(floored->map(source, Expression::Sad, v, out, confidence));
			ASSERT_TRUE(unfloored->map(source, Expression::Sad, v, g, gConfidence));
			EXPECT_EQ(out, g) << "sad has no floor in this bundle";
		}
		ExpressionVector out;
		float confidence = 0.0f;
		ASSERT_TRUE(floored->map(Expression::Angry, Expression::Neutral, v, out, confidence));
		EXPECT_LT(out(0), 1.0f) << "neutral has no floor";
	}
}

TEST(ExpressionMapper, NamesItsTargetsAndThoseWithoutAGenerator)
{
	auto whole = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }), nn::bestKernels());
	ASSERT_TRUE(whole) << whole.status().message();
	EXPECT_EQ(whole->targetList(), "neutral, happy, sad");
	EXPECT_TRUE(whole->incomplete().empty());
	auto partial = ExpressionMapper::load(test::randomBundle({ Expression::Happy, Expression::Sad }, nullptr, 1, "sad.g.l0.weight"),
					      nn::bestKernels());
	ASSERT_TRUE(partial) << partial.status().message();
	EXPECT_EQ(partial->targetList(), "neutral, happy");
	ASSERT_EQ(partial->incomplete().size(), 1u);
	EXPECT_EQ(partial->incomplete()[0], Expression::Sad);
	EXPECT_FALSE(partial->has(Expression::Sad));
}

TEST(ExpressionMapper, RefusesABadBundle)
{
	nn::ModelFile other;
	const float one = 1.0f;
	ASSERT_TRUE(other.add("scale", nn::DType::F32, { 1 }, std::span<const float>(&one, 1)));
	auto empty =
		ExpressionMapper::load(std::move(nn::ModelFile::parse(other.serialize(), "empty.mcm").value()), nn::referenceKernels());
	ASSERT_FALSE(empty);
	EXPECT_NE(empty.status().message().find("model 'empty.mcm' holds no expression mapping"), std::string::npos);

	auto noDiscriminator =
		ExpressionMapper::load(randomBundle({ Expression::Happy }, nullptr, 1, "dy.l2.weight"), nn::referenceKernels());
	ASSERT_FALSE(noDiscriminator);
	EXPECT_NE(noDiscriminator.status().message().find("network 'happy.dy'"), std::string::npos) << noDiscriminator.status().message();

	auto noMean = ExpressionMapper::load(randomBundle({ Expression::Sad }, nullptr, 1, "mean_y"), nn::referenceKernels());
	ASSERT_FALSE(noMean);
	EXPECT_NE(noMean.status().message().find("tensor 'sad.mean_y' is missing"), std::string::npos) << noMean.status().message();

	nn::ModelFile badFloor;
	const nn::ModelFile sad = randomBundle({ Expression::Sad });
	for (const nn::Tensor &t : sad.tensors())
		ASSERT_TRUE(badFloor.add(t.name, t.dtype, t.shape, std::span<const std::byte>(t.data)));
	ExpressionVector floor = ExpressionVector::Zero();
	floor(3) = 1.5f;
	ASSERT_TRUE(badFloor.add("sad.floor", nn::DType::F32, { 53 }, std::span<const float>(floor.data(), 53)));
	auto outside =
		ExpressionMapper::load(std::move(nn::ModelFile::parse(badFloor.serialize(), "maps.mcm").value()), nn::referenceKernels());
	ASSERT_FALSE(outside);
	EXPECT_NE(outside.status().message().find("model 'maps.mcm': tensor 'sad.floor' holds a weight outside 0..1"), std::string::npos)
		<< outside.status().message();
}

} // namespace
} // namespace moodcam::transform
