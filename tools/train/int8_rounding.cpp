// Greedy, data-aware int8 rounding with bias correction (see int8_rounding.hpp).
#include "tools/train/int8_rounding.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam::train {
namespace {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

Matrix weights(const nn::MlpLayerF32 &layer)
{
	Matrix w(layer.outputs, layer.inputs);
	for (int r = 0; r < layer.outputs; ++r)
		for (int c = 0; c < layer.inputs; ++c)
			w(r, c) = layer.weight[static_cast<std::size_t>(r) * layer.inputs + c];
	return w;
}

Vector biases(const nn::MlpLayerF32 &layer)
{
	Vector b(layer.outputs);
	for (int r = 0; r < layer.outputs; ++r)
		b(r) = layer.bias[r];
	return b;
}

} // namespace

std::vector<float> inputRanges(const nn::MlpF32 &net, const Eigen::MatrixXf &inputs)
{
	std::vector<float> ranges(net.layers().size(), 0.0f);
	std::vector<float> out(net.outputs());
	for (Eigen::Index c = 0; c < inputs.cols(); ++c) {
		const Eigen::VectorXf col = inputs.col(c);
		net.run(col.data(), out.data(), ranges.data());
	}
	ranges[0] = 1.0f;
	for (std::size_t l = 1; l < ranges.size(); ++l)
		ranges[l] = std::max(ranges[l] * 1.1f, 1e-3f);
	return ranges;
}

nn::MlpF32 roundForInt8(const nn::MlpF32 &net, const Eigen::MatrixXf &calibration, RoundingReport *report, int maxSamples)
{
	RoundingReport rep;
	const Eigen::Index samples = std::min<Eigen::Index>(calibration.cols(), std::max(1, maxSamples));
	// An even spread over the calibration set (sequences come in order).
	Matrix y(calibration.rows(), samples);
	for (Eigen::Index n = 0; n < samples; ++n)
		y.col(n) = calibration.col(n * calibration.cols() / samples).cast<double>();
	Matrix yHat = y; // the inputs the rounded layers so far give
	// A logit skip adds the same to the float and the rounded logits, but it moves where on the
	// sigmoid each sample is, and so the slope that weights its error.
	Matrix skip = Matrix::Zero(net.outputs(), samples);
	if (net.logitSkip())
		skip = y.unaryExpr([](double v) { return static_cast<double>(nn::skipLogit(static_cast<float>(v))); });
	std::vector<nn::MlpLayerF32> rounded = net.layers();
	const std::size_t last = rounded.size() - 1;
	for (std::size_t l = 0; l < rounded.size(); ++l) {
		nn::MlpLayerF32 &layer = rounded[l];
		const Matrix w = weights(layer);
		const Vector b = biases(layer);
		const Matrix target = (w * y).colwise() + b; // float pre-activations, outputs × samples
		// Sample weights ω: 1, or the sigmoid's slope squared on the last layer. Weighted centring:
		// the bias absorbs the mean, so only the centred error counts. With ω = 1 (hidden layers)
		// the centred inputs and A are the same for every channel.
		Vector omega = Vector::Ones(samples), meanIn;
		Matrix centred, weighted, a;
		double total = 0.0;
		const auto centre = [&] {
			total = omega.sum();
			meanIn = (yHat * omega) / total;
			centred = yHat.colwise() - meanIn;
			weighted = centred * omega.asDiagonal();
			a = weighted * centred.transpose(); // inputs × inputs
		};
		if (l != last)
			centre();
		for (int c = 0; c < layer.outputs; ++c) {
			if (l == last) {
				for (Eigen::Index n = 0; n < samples; ++n) {
					const double s = 1.0 / (1.0 + std::exp(-(target(c, n) + skip(c, n))));
					omega(n) = std::max(s * (1.0 - s), 1e-6) * std::max(s * (1.0 - s), 1e-6);
				}
				centre();
			}
			const double meanTarget = target.row(c).dot(omega) / total;
			const Vector t = target.row(c).transpose().array() - meanTarget;
			const Vector at = weighted * t;
			double m = 0.0;
			for (int k = 0; k < layer.inputs; ++k)
				m = std::max(m, std::fabs(w(c, k)));
			const double step = m > 0.0 ? m / 127.0 : 1.0; // addQuantizedMlp's scale, kept
			Vector q(layer.inputs), lo(layer.inputs), hi(layer.inputs);
			for (int k = 0; k < layer.inputs; ++k) {
				const double real = std::clamp(w(c, k) / step, -127.0, 127.0);
				q(k) = std::nearbyint(real);
				// A weight on a step (the channel's largest is on ±127) stays there: the scale holds.
				const bool onStep = std::fabs(real - q(k)) < 1e-6;
				lo(k) = onStep ? q(k) : std::max(std::floor(real), -127.0);
				hi(k) = onStep ? q(k) : std::min(std::ceil(real), 127.0);
			}
			// E(q) = step² qᵀAq − 2 step qᵀat + tᵀΩt; u = ½ ∂E/∂q = step (step A q − at).
			Vector u = step * (step * (a * q) - at);
			const auto error = [&](const Vector &qq) {
				const Vector r = step * (centred.transpose() * qq) - t;
				return r.dot(omega.asDiagonal() * r);
			};
			const double before = error(q);
			for (int pass = 0; pass < 8; ++pass) {
				bool changed = false;
				for (int k = 0; k < layer.inputs; ++k) {
					const double delta = u(k) > 0.0 ? -1.0 : 1.0;
					const double next = q(k) + delta;
					if (next < lo(k) || next > hi(k))
						continue;
					const double gain = 2.0 * delta * u(k) + step * step * a(k, k);
					if (gain >= -1e-12)
						continue;
					q(k) = next;
					u += (step * step * delta) * a.col(k);
					++rep.flipped;
					changed = true;
				}
				if (!changed)
					break;
			}
			const double after = error(q);
			rep.errorBefore += before / total;
			rep.errorAfter += after / total;
			for (int k = 0; k < layer.inputs; ++k)
				layer.weight[static_cast<std::size_t>(c) * layer.inputs + k] = static_cast<float>(step * q(k));
			// The bias that makes the weighted mean error zero.
			layer.bias[c] = static_cast<float>(meanTarget - step * q.dot(meanIn));
		}
		if (l < last) {
			const Matrix wHat = weights(layer);
			const Vector bHat = biases(layer);
			y = target.cwiseMax(0.0);
			yHat = ((wHat * yHat).colwise() + bHat).cwiseMax(0.0);
		}
	}
	if (report)
		*report = rep;
	auto out = nn::MlpF32::create(std::move(rounded), "rounded network", net.logitSkip());
	return out ? std::move(*out) : net;
}

} // namespace moodcam::train
