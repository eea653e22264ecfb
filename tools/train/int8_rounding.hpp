// Data-aware rounding of a trained network to int8 weights, before nn::addQuantizedMlp.
//
// Rounding every weight to the nearest step of its channel's scale (max |w| / 127) gives errors
// that add up along a channel; where the last layer's sigmoid is steep a single output can then
// move by a few hundredths. Here each weight still lands on one of the two steps around it, with
// the channel's scale unchanged, but which one is chosen on calibration inputs: layer by layer,
// greedy flips lower ‖ŵ·ŷ + b̂ − (w·y + b)‖² over the samples, with ŷ the inputs the already
// rounded layers give (so a layer makes up for the ones before it) and b̂ the bias that best
// absorbs the remaining mean error (bias correction). The last layer's errors are weighted by
// σ′(w·y + b)², the slope its output sees. The result is a float network whose weights are exact
// multiples of their channel's step, so addQuantizedMlp stores exactly those integers.
#pragma once

#include "core/nn/mlp.hpp"

#include <Eigen/Core>

#include <vector>

namespace moodcam::train {

struct RoundingReport {
	double errorBefore = 0.0, errorAfter = 0.0; // Σ over layers of the (weighted) squared pre-activation error
	int flipped = 0; // weights rounded the other way than the nearest step
};

// The activation ranges nn::addQuantizedMlp takes: the largest |input| of every layer over the
// columns of `inputs`, with 10 % headroom for inputs beyond the data; layer 0 takes weights in [0, 1].
std::vector<float> inputRanges(const nn::MlpF32 &net, const Eigen::MatrixXf &inputs);

// calibration: inputs as columns (net.inputs() rows); a sample of at most maxSamples columns is used.
nn::MlpF32 roundForInt8(const nn::MlpF32 &net, const Eigen::MatrixXf &calibration, RoundingReport *report = nullptr, int maxSamples = 4096);

} // namespace moodcam::train
