// Data-aware int8 rounding: every weight stays on one of the two steps around it with its
// channel's scale unchanged, and the int8 network lands closer to the float one on inputs it
// was not rounded on.
#include "tools/train/int8_rounding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace moodcam::train {
namespace {

nn::MlpF32 randomNet(std::mt19937 &rng)
{
	const int sizes[] = { 53, 100, 100, 100, 53 };
	std::vector<nn::MlpLayerF32> layers;
	for (int l = 0; l < 4; ++l) {
		nn::MlpLayerF32 layer;
		layer.inputs = sizes[l];
		layer.outputs = sizes[l + 1];
		std::normal_distribution<float> w(0.0f, 1.2f / std::sqrt(static_cast<float>(layer.inputs))), b(0.0f, 0.1f);
		for (int i = 0; i < layer.inputs * layer.outputs; ++i)
			layer.weight.push_back(w(rng));
		for (int i = 0; i < layer.outputs; ++i)
			layer.bias.push_back(b(rng));
		layers.push_back(std::move(layer));
	}
	auto net = nn::MlpF32::create(std::move(layers), "test network");
	EXPECT_TRUE(net) << net.status().message();
	return std::move(*net);
}

Eigen::MatrixXf randomInputs(std::mt19937 &rng, int n)
{
	std::uniform_real_distribution<float> u(0.0f, 1.0f);
	Eigen::MatrixXf x(53, n);
	for (Eigen::Index i = 0; i < x.size(); ++i)
		x.data()[i] = u(rng) * u(rng); // mostly small, like expression weights
	return x;
}

struct Error {
	double mean = 0.0;
	float worst = 0.0f;
};

// `stored` quantised through the bundle as the trainer does, run as int8 against `reference` in float.
Error int8Error(const nn::MlpF32 &reference, const nn::MlpF32 &stored, const Eigen::MatrixXf &calibration, const Eigen::MatrixXf &test)
{
	std::vector<float> out(53), q(53);
	nn::ModelFile file;
	EXPECT_TRUE(nn::addQuantizedMlp(file, "t.g", stored, inputRanges(stored, calibration)));
	auto parsed = nn::ModelFile::parse(file.serialize(), "test.mcm");
	auto s8 = parsed ? nn::MlpS8::load(*parsed, "t.g", 53, 53, nn::referenceKernels()) : Result<nn::MlpS8>(parsed.status());
	EXPECT_TRUE(s8) << s8.status().message();
	Error e;
	for (Eigen::Index c = 0; c < test.cols(); ++c) {
		const Eigen::VectorXf x = test.col(c);
		reference.run(x.data(), out.data());
		s8->run(x.data(), q.data());
		for (int i = 0; i < 53; ++i) {
			e.mean += std::fabs(out[i] - q[i]);
			e.worst = std::max(e.worst, std::fabs(out[i] - q[i]));
		}
	}
	e.mean /= 53.0 * static_cast<double>(test.cols());
	return e;
}

TEST(Int8Rounding, KeepsEveryChannelsScaleAndStepsBesideEachWeight)
{
	std::mt19937 rng(11);
	const nn::MlpF32 net = randomNet(rng);
	RoundingReport report;
	const nn::MlpF32 rounded = roundForInt8(net, randomInputs(rng, 1000), &report);
	ASSERT_EQ(rounded.layers().size(), net.layers().size());
	for (std::size_t l = 0; l < net.layers().size(); ++l) {
		const nn::MlpLayerF32 &a = net.layers()[l], &b = rounded.layers()[l];
		for (int c = 0; c < a.outputs; ++c) {
			float maxA = 0.0f, maxB = 0.0f;
			for (int k = 0; k < a.inputs; ++k) {
				maxA = std::max(maxA, std::fabs(a.weight[c * a.inputs + k]));
				maxB = std::max(maxB, std::fabs(b.weight[c * a.inputs + k]));
			}
			ASSERT_NEAR(maxB, maxA, 1e-6f * maxA) << "layer " << l << " channel " << c;
			const float step = maxA / 127.0f;
			for (int k = 0; k < a.inputs; ++k) {
				const float q = b.weight[c * a.inputs + k] / step, real = a.weight[c * a.inputs + k] / step;
				ASSERT_NEAR(q, std::nearbyint(q), 1e-3f) << "not on a step: layer " << l << " channel " << c;
				ASSERT_LT(std::fabs(q - real), 1.0f + 1e-3f) << "not a step beside the weight";
			}
		}
	}
	EXPECT_GT(report.flipped, 100);
	// Greedy flips never raise a channel's error; over the layers it falls by a third here.
	EXPECT_LT(report.errorAfter, 0.8 * report.errorBefore);
}

TEST(Int8Rounding, TheInt8NetworkFollowsTheFloatOneCloserOnNewInputs)
{
	std::mt19937 rng(12);
	const nn::MlpF32 net = randomNet(rng);
	const Eigen::MatrixXf calibration = randomInputs(rng, 2000), test = randomInputs(rng, 500);
	const nn::MlpF32 rounded = roundForInt8(net, calibration);
	const Error nearest = int8Error(net, net, calibration, test), ours = int8Error(net, rounded, calibration, test);
	std::printf("int8 vs float on new inputs: nearest step mean %.5f worst %.4f; rounded on data mean %.5f worst %.4f\n", nearest.mean,
		    nearest.worst, ours.mean, ours.worst);
	EXPECT_LT(ours.mean, 0.5 * nearest.mean);
	EXPECT_LT(ours.worst, nearest.worst);
	EXPECT_LE(ours.worst, 0.01f);
}

} // namespace
} // namespace moodcam::train
