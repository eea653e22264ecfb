// Expression-map bundles of small random networks, and a random lip basis, for the transform tests.
#pragma once

#include "core/nn/mlp.hpp"
#include "core/transform/expression_mapper.hpp"
#include "core/transform/temporal_transform.hpp"

#include <gtest/gtest.h>

#include <random>

namespace moodcam::transform::test {

inline nn::MlpF32 randomNet(std::mt19937 &rng, int outputs, int hidden = 16)
{
	const int sizes[] = { fit::kNumExpressions, hidden, hidden, hidden, outputs };
	std::vector<nn::MlpLayerF32> layers;
	for (int l = 0; l < 4; ++l) {
		nn::MlpLayerF32 layer { sizes[l], sizes[l + 1], {}, {} };
		std::normal_distribution<float> w(0.0f, 1.2f / std::sqrt(static_cast<float>(sizes[l])));
		for (int i = 0; i < sizes[l] * sizes[l + 1]; ++i)
			layer.weight.push_back(w(rng));
		layer.bias.assign(sizes[l + 1], 0.05f);
		layers.push_back(std::move(layer));
	}
	return std::move(nn::MlpF32::create(std::move(layers), "random").value());
}

struct PairNets {
	nn::MlpF32 g, f, dx, dy;
};

// A bundle with a pair for each target; skip (by tensor suffix, "dy.l0.weight") leaves one tensor out.
inline nn::ModelFile randomBundle(const std::vector<Expression> &targets, std::vector<PairNets> *nets = nullptr, unsigned seed = 1,
				  const std::string &skip = {})
{
	std::mt19937 rng(seed);
	nn::ModelFile built;
	const std::vector<float> ranges { 1.0f, 4.0f, 4.0f, 4.0f };
	for (Expression t : targets) {
		PairNets p { randomNet(rng, 53), randomNet(rng, 53), randomNet(rng, 1), randomNet(rng, 1) };
		const std::string name = expressionName(t);
		EXPECT_TRUE(nn::addQuantizedMlp(built, name + ".g", p.g, ranges));
		EXPECT_TRUE(nn::addQuantizedMlp(built, name + ".f", p.f, ranges));
		EXPECT_TRUE(nn::addQuantizedMlp(built, name + ".dx", p.dx, ranges));
		EXPECT_TRUE(nn::addQuantizedMlp(built, name + ".dy", p.dy, ranges));
		ExpressionVector mx = ExpressionVector::Constant(0.1f), my = ExpressionVector::Constant(0.1f);
		my(static_cast<int>(t)) = 0.6f; // a distinct shape per target
		EXPECT_TRUE(built.add(name + ".mean_x", nn::DType::F32, { 53 }, std::span<const float>(mx.data(), 53)));
		EXPECT_TRUE(built.add(name + ".mean_y", nn::DType::F32, { 53 }, std::span<const float>(my.data(), 53)));
		if (nets)
			nets->push_back(std::move(p));
	}
	nn::ModelFile file;
	for (const nn::Tensor &t : built.tensors())
		if (skip.empty() || t.name.size() < skip.size() || t.name.compare(t.name.size() - skip.size(), skip.size(), skip) != 0) {
			EXPECT_TRUE(file.add(t.name, t.dtype, t.shape, std::span<const std::byte>(t.data)));
		}
	return std::move(nn::ModelFile::parse(file.serialize(), "maps.mcm").value());
}

// Lip displacements of a plausible size: up to ~1 cm per unit weight.
inline LipBasis randomLipBasis(unsigned seed = 3)
{
	std::mt19937 rng(seed);
	std::normal_distribution<float> d(0.0f, 0.3f);
	LipBasis b;
	for (int r = 0; r < kLipRows; ++r)
		for (int c = 0; c < fit::kNumExpressions; ++c)
			b(r, c) = d(rng);
	return b;
}

inline ExpressionVector randomExpression(std::mt19937 &rng, float scale = 0.6f)
{
	std::uniform_real_distribution<float> u(0.0f, 1.0f);
	ExpressionVector v;
	for (int i = 0; i < fit::kNumExpressions; ++i)
		v(i) = scale * u(rng) * u(rng);
	return v;
}

} // namespace moodcam::transform::test
