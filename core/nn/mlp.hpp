// Small fully connected networks (the expression mapping's generators and discriminators): a
// float form for training checks and calibration, and the int8 form the box runs.
//
// Shape: layer l maps in_l → out_l; hidden layers end in ReLU, the last in a sigmoid.
//   y_l = ReLU(W_l y_{l−1} + b_l),  W_l [out_l × in_l],  output σ(W_L y_{L−1} + b_L).
//
// Bundle tensors for a network stored under `prefix` ("happy.g"), layer l = 0, 1, ...:
//   prefix.l<l>.weight        S8  [out][in]   real w = weight_scale[c] · q (per output channel)
//   prefix.l<l>.weight_scale  F32 [out]
//   prefix.l<l>.bias          F32 [out]       real bias; quantised at load (kernels.hpp terms)
//   prefix.l<l>.input_range   F32 [1]         largest |input| of the layer; the activation scale
//                                             is range / 32767 (layer 0: the input, e.g. 1 for [0, 1])
//   prefix.logit_skip         F32 [1]         optional; 1: the network has a logit skip (below)
// At load every size is padded to a multiple of 8 with zeros (the kernels' channel block), so the
// padded lanes contribute nothing.
//
// Logit skip (a generator: as many outputs as inputs): the output is σ(W_L y_{L−1} + b_L + logit(x̂))
// with x̂ the network's input clamped to [kSkipFloor, 1 − kSkipFloor]. The layers then give the
// change of each weight in logit space; a last layer that gives 0 is the identity (above the
// floor), so what the input has and the target does not change passes through.
#pragma once

#include "core/base/status.hpp"
#include "core/nn/kernels/kernels.hpp"
#include "core/nn/model_file.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace moodcam::nn {

inline constexpr int kMaxMlpLayers = 6;
inline constexpr int kMaxMlpWidth = 256; // padded width of any layer's input or output
inline constexpr float kSkipFloor = 0.01f;

// logit(clamp(x, kSkipFloor, 1 − kSkipFloor)): the skip term, shared by training and the box.
float skipLogit(float x) noexcept;

struct MlpLayerF32 {
	int inputs = 0;
	int outputs = 0;
	std::vector<float> weight; // [outputs][inputs]
	std::vector<float> bias; // [outputs]
};

// Float network (Eigen matrix-vector products). run() allocates nothing.
class MlpF32
{
public:
	// Checks the shapes chain and every value is finite; `what` names the network in messages. A
	// logit skip needs as many outputs as inputs.
	static Result<MlpF32> create(std::vector<MlpLayerF32> layers, const std::string &what, bool logitSkip = false);

	int inputs() const noexcept { return layers_.front().inputs; }
	int outputs() const noexcept { return layers_.back().outputs; }
	bool logitSkip() const noexcept { return logitSkip_; }
	const std::vector<MlpLayerF32> &layers() const noexcept { return layers_; }

	// in [inputs()] → out [outputs()]. maxAbs, when given, is widened with the largest |input| of
	// each layer (size layers().size()) — the calibration of the int8 form.
	void run(const float *in, float *out, float *maxAbs = nullptr) const noexcept;

private:
	std::vector<MlpLayerF32> layers_;
	bool logitSkip_ = false;
};

// Writes `net` quantised under `prefix` (the terms above), its logit skip included. inputRanges[l]
// is the largest |input| of layer l the network will see (calibration); a range ≤ 0 is an error.
Status addQuantizedMlp(ModelFile &file, const std::string &prefix, const MlpF32 &net, const std::vector<float> &inputRanges);

// σ(x) by the table the int8 form uses (see MlpS8).
float sigmoidFromTable(float x) noexcept;

// Int8 weights, int16 activations, int32 accumulators, on one kernel path. The last layer's
// logits come out in float (fullyConnectedS16) and pass through a 2049-entry sigmoid table with
// linear interpolation over [−8, 8] (error < 2e-6, as the test measures), shared by every path, so all paths are
// bit-exact. Buffers are planned at load; run() allocates nothing.
class MlpS8
{
public:
	// The network under `prefix`, which must map `inputs` → `outputs` values.
	static Result<MlpS8> load(const ModelFile &file, std::string_view prefix, int inputs, int outputs, const KernelSet &kernels);

	int inputs() const noexcept { return inputs_; }
	int outputs() const noexcept { return outputs_; }
	int layerCount() const noexcept { return static_cast<int>(layers_.size()); }
	bool logitSkip() const noexcept { return logitSkip_; }
	const KernelSet &kernels() const noexcept { return *kernels_; }

	// in [inputs()] real values (clamped to the layer-0 range) → out [outputs()] in (0, 1).
	void run(const float *in, float *out) noexcept;

private:
	struct Layer {
		int inputs = 0, outputs = 0; // padded
		std::vector<std::int16_t> packed;
		std::vector<std::int32_t> bias;
		std::vector<float> multipliers; // hidden: s_in · s_w[c] / s_out; last: s_in · s_w[c]
	};
	const KernelSet *kernels_ = nullptr;
	int inputs_ = 0, outputs_ = 0;
	float inputScale_ = 1.0f; // real input = inputScale_ · q
	bool logitSkip_ = false;
	std::vector<Layer> layers_;
	std::array<float, kMaxMlpWidth> skip_ {}; // logit(x̂) of the quantised input
	std::array<std::int16_t, kMaxMlpWidth> bufA_ {}, bufB_ {};
	std::array<float, kMaxMlpWidth> logits_ {};
};

} // namespace moodcam::nn
