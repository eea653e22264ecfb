// Eq. 6: the confidence-weighted window of mapped expressions, pulled to the tracked lips.
#include "core/transform/temporal_transform.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace moodcam::transform {

LipBasis lipBasis(const fit::FaceModel &model) noexcept
{
	LipBasis b;
	for (int i = 0; i < fit::kNumKeyLipVertices; ++i)
		for (int j = 0; j < fit::kNumExpressions; ++j)
			b.block<3, 1>(3 * i, j) = model.expressionDelta(j, model.keyLipVertices[i]);
	return b;
}

std::array<bool, fit::kNumExpressions> shapesStartingWith(const fit::FaceModel &model, std::initializer_list<const char *> prefixes)
{
	std::array<bool, fit::kNumExpressions> shapes {};
	for (int j = 0; j < fit::kNumExpressions; ++j)
		for (const char *prefix : prefixes)
			shapes[j] = shapes[j] || model.expressionNames[j].rfind(prefix, 0) == 0;
	return shapes;
}

std::array<bool, fit::kNumExpressions> eyeMovementShapes(const fit::FaceModel &model)
{
	return shapesStartingWith(model, { "eyeLook", "eyeBlink" });
}

Status TemporalTransform::configure(const LipBasis &basis, const TemporalSettings &settings)
{
	if (settings.windowRadius < 0 || settings.windowRadius > kMaxWindowRadius)
		return invalidArgument("transform window radius " + std::to_string(settings.windowRadius) + " is outside 0.." +
				       std::to_string(kMaxWindowRadius));
	if (!(settings.lipWeight >= 0.0f) || !std::isfinite(settings.lipWeight))
		return invalidArgument("transform lip weight must be a finite number >= 0");
	if (!(settings.correctionSmoothing >= 0.0f) || !std::isfinite(settings.correctionSmoothing))
		return invalidArgument("transform correction smoothing must be a finite number >= 0");
	if (!basis.allFinite())
		return invalidArgument("transform lip basis holds a non-finite value");
	settings_ = settings;
	basis_ = basis;
	// Key lip vertices in order 51, 62, 66, 57 (fit::FaceModel::keyLipVertices); row 3i + 1 is y.
	openings_.row(0) = basis_.row(3 * 1 + 1) - basis_.row(3 * 2 + 1);
	openings_.row(1) = basis_.row(3 * 0 + 1) - basis_.row(3 * 3 + 1);
	btb_ = (openings_.transpose() * openings_).cast<double>();
	h_ = (1.0 + static_cast<double>(settings_.correctionSmoothing)) * Mat::Identity() + static_cast<double>(settings_.lipWeight) * btb_;
	reset();
	return Status::ok();
}

fit::BoxQpResult TemporalTransform::solve(const ExpressionVector &blended, const ExpressionVector &tracked,
					  const ExpressionVector &previousCorrection, ExpressionVector &out, const Eigen::Vector2f &opening,
					  float upper) const noexcept
{
	using Vec = Eigen::Matrix<double, fit::kNumExpressions, 1>;
	const double beta = settings_.correctionSmoothing;
	const Vec g = (1.0 + beta) * blended.cast<double>() + beta * previousCorrection.cast<double>() +
		      settings_.lipWeight * (btb_ * tracked.cast<double>() + (openings_.transpose() * opening).cast<double>());
	Vec lo = Vec::Zero(), hi = Vec::Constant(std::isfinite(upper) ? std::max(1.0, static_cast<double>(upper)) : 1.0);
	Vec x = out.cast<double>();
	for (int j = 0; j < fit::kNumExpressions; ++j)
		if (settings_.followSource[j])
			lo(j) = hi(j) = std::clamp(static_cast<double>(tracked(j)), 0.0, 1.0);
	const fit::BoxQpResult r = fit::solveBoxQp<fit::kNumExpressions, double>(h_, g, lo, hi, x, kMaxQpIterations);
	out = x.cast<float>();
	return r;
}

bool TemporalTransform::push(const ExpressionVector &tracked, const ExpressionVector &mapped, float confidence, ExpressionVector &out,
			     ExpressionVector &source, const Eigen::Vector2f &opening, float upper) noexcept
{
	constexpr int ring = 2 * kMaxWindowRadius + 1;
	const int k = settings_.windowRadius, t = count_;
	ring_[t % ring] = { tracked, mapped, std::isfinite(confidence) ? std::max(confidence, 0.0f) : 0.0f,
			    opening.allFinite() ? opening : Eigen::Vector2f::Zero(), upper };
	++count_;
	const int centre = t - k;
	if (centre < 0)
		return false;
	ExpressionVector blended = ExpressionVector::Zero(), plain = ExpressionVector::Zero();
	float weights = 0.0f;
	int frames = 0;
	for (int j = std::max(0, centre - k); j <= t; ++j) {
		const Entry &e = ring_[j % ring];
		blended += e.weight * e.mapped;
		plain += e.mapped;
		weights += e.weight;
		++frames;
	}
	// Discriminators that reject every frame of the window leave no preference: equal weights.
	blended = weights > 1e-6f ? ExpressionVector(blended / weights) : ExpressionVector(plain / static_cast<float>(frames));
	const Entry &c = ring_[centre % ring];
	source = c.tracked;
	out = last_;
	solve(blended, c.tracked, correction_, out, c.opening, c.upper);
	last_ = out;
	correction_ = out - blended;
	return true;
}

std::array<float, 2> TemporalTransform::openingDifference(const ExpressionVector &a, const ExpressionVector &b) const noexcept
{
	const Eigen::Vector2f d = openings_ * (a - b);
	return { d(0), d(1) };
}

std::array<float, fit::kNumKeyLipVertices> TemporalTransform::lipDistance(const ExpressionVector &a,
									  const ExpressionVector &b) const noexcept
{
	const Eigen::Matrix<float, kLipRows, 1> d = basis_ * (a - b);
	std::array<float, fit::kNumKeyLipVertices> out {};
	for (int i = 0; i < fit::kNumKeyLipVertices; ++i)
		out[i] = d.segment<3>(3 * i).norm();
	return out;
}

} // namespace moodcam::transform
