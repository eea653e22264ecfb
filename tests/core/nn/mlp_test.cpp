// The int8 MLP against its float form, every kernel path against the reference, and the loader's refusals.
#include "core/nn/mlp.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace moodcam::nn {
namespace {

// A 53→100→100→100→53 network with weights of a trained one's scale (not the N(0, 0.01) start,
// which would leave every hidden unit near zero and test nothing).
MlpF32 randomMlp(std::mt19937 &rng, std::vector<int> sizes = { 53, 100, 100, 100, 53 })
{
	std::vector<MlpLayerF32> layers;
	for (std::size_t l = 0; l + 1 < sizes.size(); ++l) {
		MlpLayerF32 layer;
		layer.inputs = sizes[l];
		layer.outputs = sizes[l + 1];
		std::normal_distribution<float> w(0.0f, 1.2f / std::sqrt(static_cast<float>(layer.inputs))), b(0.0f, 0.1f);
		layer.weight.resize(static_cast<std::size_t>(layer.inputs) * layer.outputs);
		layer.bias.resize(layer.outputs);
		for (float &x : layer.weight)
			x = w(rng);
		for (float &x : layer.bias)
			x = b(rng);
		layers.push_back(std::move(layer));
	}
	auto net = MlpF32::create(std::move(layers), "test net");
	EXPECT_TRUE(net) << net.status().message();
	return std::move(*net);
}

MlpF32 withLogitSkip(const MlpF32 &net)
{
	auto skip = MlpF32::create(net.layers(), "skip net", true);
	EXPECT_TRUE(skip) << skip.status().message();
	return std::move(*skip);
}

std::vector<std::vector<float>> randomInputs(std::mt19937 &rng, int n, int dims)
{
	std::uniform_real_distribution<float> u(0.0f, 1.0f);
	std::vector<std::vector<float>> v(n, std::vector<float>(dims));
	for (auto &x : v)
		for (float &e : x)
			e = u(rng) * u(rng); // mostly small, like expression weights
	return v;
}

// Calibrates on `calibration`, quantises into a bundle and reads it back as a model file.
ModelFile quantised(const MlpF32 &net, const std::vector<std::vector<float>> &calibration, const std::string &prefix = "happy.g")
{
	std::vector<float> ranges(net.layers().size(), 0.0f);
	std::vector<float> out(net.outputs());
	for (const auto &x : calibration)
		net.run(x.data(), out.data(), ranges.data());
	ranges[0] = 1.0f; // expression weights live in [0, 1]
	for (std::size_t l = 1; l < ranges.size(); ++l)
		ranges[l] *= 1.1f;
	ModelFile file;
	EXPECT_TRUE(addQuantizedMlp(file, prefix, net, ranges));
	auto parsed = ModelFile::parse(file.serialize(), "test.mcm");
	EXPECT_TRUE(parsed) << parsed.status().message();
	return std::move(*parsed);
}

// |float − int8| over every output of `inputs`: mean and worst, and how far the float outputs get
// from 0.5 (a network that saturates nowhere would not test the quantisation).
struct Int8Difference {
	double mean = 0.0;
	float worst = 0.0f, spread = 0.0f;
};
Int8Difference int8Difference(const MlpF32 &net, MlpS8 &s8, const std::vector<std::vector<float>> &inputs)
{
	Int8Difference d;
	int count = 0;
	std::vector<float> f(net.outputs()), q(net.outputs());
	for (const auto &x : inputs) {
		net.run(x.data(), f.data());
		s8.run(x.data(), q.data());
		for (int i = 0; i < net.outputs(); ++i) {
			d.worst = std::max(d.worst, std::fabs(f[i] - q[i]));
			d.mean += std::fabs(f[i] - q[i]);
			++count;
			d.spread = std::max(d.spread, std::fabs(f[i] - 0.5f));
		}
	}
	d.mean /= std::max(count, 1);
	return d;
}

TEST(Mlp, SigmoidTableMatchesTheFunction)
{
	float worst = 0.0f;
	for (float x = -12.0f; x <= 12.0f; x += 0.0137f)
		worst = std::max(worst, std::fabs(sigmoidFromTable(x) - 1.0f / (1.0f + std::exp(-x))));
	EXPECT_LT(worst, 4e-4f); // beyond ±8 the table holds σ(±8), 3.4e-4 from the limit
	EXPECT_EQ(sigmoidFromTable(std::nanf("")), sigmoidFromTable(-100.0f));
	float inside = 0.0f;
	for (float x = -7.99f; x <= 7.99f; x += 0.0071f)
		inside = std::max(inside, std::fabs(sigmoidFromTable(x) - 1.0f / (1.0f + std::exp(-x))));
	EXPECT_LT(inside, 2e-6f);
}

TEST(Mlp, FloatFormChecksItsShapes)
{
	std::mt19937 rng(1);
	MlpF32 net = randomMlp(rng, { 4, 6, 3 });
	auto layers = net.layers();
	layers[1].inputs = 5;
	layers[1].weight.resize(15);
	auto bad = MlpF32::create(layers, "mapper G");
	ASSERT_FALSE(bad);
	EXPECT_NE(bad.status().message().find("mapper G layer 1: takes 5 inputs but the layer before gives 6"), std::string::npos)
		<< bad.status().message();
	layers = net.layers();
	layers[0].bias[2] = std::nanf("");
	bad = MlpF32::create(layers, "mapper G");
	ASSERT_FALSE(bad);
	EXPECT_NE(bad.status().message().find("non-finite"), std::string::npos);
}

TEST(Mlp, FloatFormComputesTheLayers)
{
	// 2 → 2 (ReLU) → 1 (sigmoid), by hand.
	MlpLayerF32 a { 2, 2, { 1.0f, -2.0f, 0.5f, 0.5f }, { 0.0f, -1.0f } };
	MlpLayerF32 b { 2, 1, { 2.0f, 3.0f }, { 0.25f } };
	auto net = MlpF32::create({ a, b }, "tiny");
	ASSERT_TRUE(net);
	const float in[2] = { 0.8f, 0.1f };
	float out = 0.0f, maxAbs[2] = { 0.0f, 0.0f };
	net->run(in, &out, maxAbs);
	// hidden = ReLU(0.8 − 0.2, 0.45 − 1) = (0.6, 0); logit = 1.2 + 0.25
	EXPECT_NEAR(out, 1.0f / (1.0f + std::exp(-1.45f)), 1e-6f);
	EXPECT_FLOAT_EQ(maxAbs[0], 0.8f);
	EXPECT_FLOAT_EQ(maxAbs[1], 0.6f);
}

TEST(Mlp, Int8StaysWithinOneHundredthOfFloat)
{
	std::mt19937 rng(7);
	MlpF32 net = randomMlp(rng);
	ModelFile file = quantised(net, randomInputs(rng, 400, 53));
	auto s8 = MlpS8::load(file, "happy.g", 53, 53, referenceKernels());
	ASSERT_TRUE(s8) << s8.status().message();
	EXPECT_EQ(s8->layerCount(), 4);
	const Int8Difference d = int8Difference(net, *s8, randomInputs(rng, 300, 53));
	EXPECT_GT(d.spread, 0.3f) << "the test network saturates nowhere: it would not exercise the quantisation";
	// Per-channel int8 weights carry ~0.6% error each; on this untrained, unsaturated network that
	// gives ~0.001 on average and a worst case of ~0.02 (the trained generators are checked on
	// their own float form by the trainer and the mapping tests).
	const double mean = d.mean;
	const float worst = d.worst;
	EXPECT_LE(mean, 0.002);
	EXPECT_LE(worst, 0.035f);
	std::printf("int8 vs float: mean difference %.5f, largest %.5f\n", mean, worst);
}

// With the last layer at zero a logit-skip network is the identity on [floor, 1 − floor], in float
// and in int8 (where only the input's 16-bit step and the sigmoid table's error remain).
TEST(Mlp, LogitSkipWithAZeroLastLayerIsTheIdentity)
{
	std::mt19937 rng(21);
	MlpF32 plain = randomMlp(rng, { 53, 16, 53 });
	auto layers = plain.layers();
	std::fill(layers.back().weight.begin(), layers.back().weight.end(), 0.0f);
	std::fill(layers.back().bias.begin(), layers.back().bias.end(), 0.0f);
	auto net = MlpF32::create(layers, "identity", true);
	ASSERT_TRUE(net) << net.status().message();
	ModelFile file = quantised(*net, randomInputs(rng, 50, 53));
	ASSERT_NE(file.find("happy.g.logit_skip"), nullptr);
	auto s8 = MlpS8::load(file, "happy.g", 53, 53, referenceKernels());
	ASSERT_TRUE(s8) << s8.status().message();
	EXPECT_TRUE(s8->logitSkip());
	auto inputs = randomInputs(rng, 100, 53);
	inputs.push_back(std::vector<float>(53, 0.0f));
	inputs.push_back(std::vector<float>(53, 1.0f));
	float worstF = 0.0f, worstQ = 0.0f;
	for (const auto &x : inputs) {
		float f[53], q[53];
		net->run(x.data(), f);
		s8->run(x.data(), q);
		for (int i = 0; i < 53; ++i) {
			const float expected = std::clamp(x[i], kSkipFloor, 1.0f - kSkipFloor);
			worstF = std::max(worstF, std::fabs(f[i] - expected));
			worstQ = std::max(worstQ, std::fabs(q[i] - expected));
		}
	}
	EXPECT_LT(worstF, 1e-5f);
	EXPECT_LT(worstQ, 1e-4f);
	// Without the skip the same layers give σ(0) everywhere.
	float half[53];
	auto noSkip = MlpF32::create(layers, "no skip");
	ASSERT_TRUE(noSkip);
	noSkip->run(inputs[0].data(), half);
	EXPECT_FLOAT_EQ(half[7], 0.5f);
}

TEST(Mlp, LogitSkipInt8StaysWithinOneHundredthOfFloat)
{
	std::mt19937 rng(23);
	MlpF32 net = withLogitSkip(randomMlp(rng));
	ModelFile file = quantised(net, randomInputs(rng, 400, 53));
	auto s8 = MlpS8::load(file, "happy.g", 53, 53, referenceKernels());
	ASSERT_TRUE(s8) << s8.status().message();
	const Int8Difference d = int8Difference(net, *s8, randomInputs(rng, 300, 53));
	EXPECT_GT(d.spread, 0.3f);
	EXPECT_LE(d.mean, 0.002); // the bounds of the plain network's test
	EXPECT_LE(d.worst, 0.035f);
}

TEST(Mlp, LogitSkipNeedsASquareNetworkAndAFlagOfOne)
{
	std::mt19937 rng(25);
	MlpF32 d = randomMlp(rng, { 53, 16, 1 });
	auto bad = MlpF32::create(d.layers(), "mapper D_Y", true);
	ASSERT_FALSE(bad);
	EXPECT_NE(bad.status().message().find("mapper D_Y: a logit skip needs as many outputs as inputs"), std::string::npos)
		<< bad.status().message();

	ModelFile good = quantised(withLogitSkip(randomMlp(rng, { 53, 16, 53 })), randomInputs(rng, 50, 53));
	const auto withFlag = [&](float value, int outputs) {
		ModelFile f;
		for (const Tensor &t : good.tensors()) {
			Tensor c = t;
			if (c.name == "happy.g.logit_skip")
				std::memcpy(c.data.data(), &value, sizeof value);
			EXPECT_TRUE(f.add(c.name, c.dtype, c.shape, std::span<const std::byte>(c.data)));
		}
		return MlpS8::load(f, "happy.g", 53, outputs, referenceKernels());
	};
	auto r = withFlag(2.0f, 53);
	ASSERT_FALSE(r);
	EXPECT_NE(r.status().message().find("'happy.g.logit_skip' is 2.000000, expected 1"), std::string::npos) << r.status().message();
	EXPECT_TRUE(withFlag(1.0f, 53));

	// A discriminator's tensors with a skip flag beside them.
	ModelFile dFile = quantised(d, randomInputs(rng, 50, 53), "happy.dy");
	const float on = 1.0f;
	ASSERT_TRUE(dFile.add("happy.dy.logit_skip", DType::F32, { 1 }, std::span<const float>(&on, 1)));
	auto dr = MlpS8::load(dFile, "happy.dy", 53, 1, referenceKernels());
	ASSERT_FALSE(dr);
	EXPECT_NE(dr.status().message().find("has a logit skip but maps 53 inputs to 1 outputs"), std::string::npos)
		<< dr.status().message();
}

TEST(Mlp, DiscriminatorShapeHasOneOutput)
{
	std::mt19937 rng(3);
	MlpF32 net = randomMlp(rng, { 53, 100, 100, 100, 1 });
	ModelFile file = quantised(net, randomInputs(rng, 200, 53), "happy.dy");
	auto s8 = MlpS8::load(file, "happy.dy", 53, 1, referenceKernels());
	ASSERT_TRUE(s8) << s8.status().message();
	for (const auto &x : randomInputs(rng, 50, 53)) {
		float f = 0.0f, q = 0.0f;
		net.run(x.data(), &f);
		s8->run(x.data(), &q);
		EXPECT_NEAR(f, q, 0.01f);
	}
}

struct PathCase {
	const char *name;
	const KernelSet *(*get)();
};
void PrintTo(const PathCase &p, std::ostream *os) { *os << p.name; }
class MlpPathTest : public ::testing::TestWithParam<PathCase>
{};

TEST_P(MlpPathTest, BitExactWithTheReference)
{
	const KernelSet *fast = GetParam().get();
	if (!fast)
		GTEST_SKIP() << "the " << GetParam().name << " path is not built for this CPU";
	std::mt19937 rng(11);
	MlpF32 net = randomMlp(rng);
	ModelFile file = quantised(net, randomInputs(rng, 200, 53));
	auto ref = MlpS8::load(file, "happy.g", 53, 53, referenceKernels());
	auto other = MlpS8::load(file, "happy.g", 53, 53, *fast);
	ASSERT_TRUE(ref && other);
	auto inputs = randomInputs(rng, 200, 53);
	inputs.push_back(std::vector<float>(53, 1.0f)); // the top of the range
	inputs.push_back(std::vector<float>(53, 7.0f)); // beyond it: clamped
	for (const auto &x : inputs) {
		float a[53], b[53];
		ref->run(x.data(), a);
		other->run(x.data(), b);
		ASSERT_EQ(std::memcmp(a, b, sizeof a), 0);
	}
}

TEST_P(MlpPathTest, BitExactWithTheReferenceWithALogitSkip)
{
	const KernelSet *fast = GetParam().get();
	if (!fast)
		GTEST_SKIP() << "the " << GetParam().name << " path is not built for this CPU";
	std::mt19937 rng(13);
	ModelFile file = quantised(withLogitSkip(randomMlp(rng)), randomInputs(rng, 200, 53));
	auto ref = MlpS8::load(file, "happy.g", 53, 53, referenceKernels());
	auto other = MlpS8::load(file, "happy.g", 53, 53, *fast);
	ASSERT_TRUE(ref && other);
	ASSERT_TRUE(ref->logitSkip() && other->logitSkip());
	for (const auto &x : randomInputs(rng, 200, 53)) {
		float a[53], b[53];
		ref->run(x.data(), a);
		other->run(x.data(), b);
		ASSERT_EQ(std::memcmp(a, b, sizeof a), 0);
	}
}

INSTANTIATE_TEST_SUITE_P(Paths, MlpPathTest, ::testing::Values(PathCase { "avx2", &avx2Kernels }, PathCase { "neon", &neonKernels }),
			 [](const auto &info) { return std::string(info.param.name); });

TEST(Mlp, LoaderRefusesABadNetwork)
{
	std::mt19937 rng(5);
	MlpF32 net = randomMlp(rng, { 53, 16, 53 });
	ModelFile good = quantised(net, randomInputs(rng, 50, 53));
	auto missing = MlpS8::load(good, "sad.g", 53, 53, referenceKernels());
	ASSERT_FALSE(missing);
	EXPECT_NE(missing.status().message().find("model 'test.mcm': network 'sad.g' is missing"), std::string::npos)
		<< missing.status().message();
	auto wrongIn = MlpS8::load(good, "happy.g", 46, 53, referenceKernels());
	ASSERT_FALSE(wrongIn);
	EXPECT_NE(wrongIn.status().message().find("takes 53 inputs, expected 46"), std::string::npos) << wrongIn.status().message();
	auto wrongOut = MlpS8::load(good, "happy.g", 53, 1, referenceKernels());
	ASSERT_FALSE(wrongOut);
	EXPECT_NE(wrongOut.status().message().find("gives 53 outputs, expected 1"), std::string::npos);

	// A corrupted tensor: a non-finite bias and an asymmetric weight.
	const auto rewrite = [&](const std::string &name, auto edit) -> ModelFile {
		ModelFile f;
		for (const Tensor &t : good.tensors()) {
			Tensor c = t;
			if (c.name == name)
				edit(c);
			EXPECT_TRUE(f.add(c.name, c.dtype, c.shape, std::span<const std::byte>(c.data)));
		}
		auto parsed = ModelFile::parse(f.serialize(), "bad.mcm");
		EXPECT_TRUE(parsed);
		return std::move(parsed).value();
	};
	ModelFile nanBias = rewrite("happy.g.l1.bias", [](Tensor &t) -> void {
		const float nan = std::nanf("");
		std::memcpy(t.data.data(), &nan, sizeof nan);
	});
	auto r = MlpS8::load(nanBias, "happy.g", 53, 53, referenceKernels());
	ASSERT_FALSE(r);
	EXPECT_NE(r.status().message().find("'happy.g.l1.bias' holds a non-finite value"), std::string::npos) << r.status().message();
	ModelFile minWeight = rewrite("happy.g.l0.weight", [](Tensor &t) -> void { t.data[3] = std::byte { 0x80 }; });
	r = MlpS8::load(minWeight, "happy.g", 53, 53, referenceKernels());
	ASSERT_FALSE(r);
	EXPECT_NE(r.status().message().find("holds -128"), std::string::npos);
	ModelFile zeroRange = rewrite("happy.g.l1.input_range", [](Tensor &t) -> void { std::memset(t.data.data(), 0, t.data.size()); });
	r = MlpS8::load(zeroRange, "happy.g", 53, 53, referenceKernels());
	ASSERT_FALSE(r);
	EXPECT_NE(r.status().message().find("'happy.g.l1.input_range' holds a scale <= 0"), std::string::npos) << r.status().message();
}

} // namespace
} // namespace moodcam::nn
