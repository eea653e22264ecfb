// The 68-point landmark network of face-api (DESIGN.md §2): a float implementation for accuracy
// checks and calibration, and the int8-weight, int16-activation implementation the box runs.
//
// Input: the face square resized to 112×112 RGB, NHWC. Four dense blocks (32, 64, 128, 256
// channels; 112→56→28→14→7), global average pool, 256→136 fully connected. Output: 68 (x, y)
// pairs in [0, 1] of the input square, iBUG-68 order.
#pragma once

#include "core/base/status.hpp"
#include "core/nn/kernels/kernels.hpp"
#include "core/nn/model_file.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace moodcam::nn {

inline constexpr int kLandmarkInputSize = 112;
inline constexpr int kLandmarkInputValues = kLandmarkInputSize * kLandmarkInputSize * 3;
inline constexpr int kNumLandmarks = 68;
inline constexpr int kLandmarkOutputs = 2 * kNumLandmarks;
inline constexpr int kNumDenseBlocks = 4;
inline constexpr float kLandmarkMeanRgb[3] = { 122.782f, 117.001f, 104.298f };

struct DenseBlockSpec {
	int cin;
	int cout;
	int inSize; // input height = width; the block halves it
};
inline constexpr DenseBlockSpec kDenseBlocks[kNumDenseBlocks] = { { 3, 32, 112 }, { 32, 64, 56 }, { 64, 128, 28 }, { 128, 256, 14 } };

// Largest |value| of each tensor the int8 network quantises, gathered by the float network
// over calibration faces. Block b's conv outputs and their running sums share one scale.
struct ActivationRanges {
	float block[kNumDenseBlocks] = {};
	float depthwise[kNumDenseBlocks][4] = {}; // [block][conv]; conv 0 of block 0 has none

	void merge(const ActivationRanges &o);
};

// Float network with face-api's own tensor names and layouts (filters HWIO, fc [in, out]).
class LandmarkNetF32
{
public:
	static Result<LandmarkNetF32> load(const ModelFile &model);

	// input: normalised RGB ((v − mean) / 255), [112][112][3]. Writes 136 values.
	// Grows its scratch buffers on the first call. ranges, when given, is widened to cover this run.
	void run(const float *input, float *out, ActivationRanges *ranges = nullptr);

private:
	struct Conv {
		std::vector<float> depthwise; // [3][3][cin]
		std::vector<float> weights; // pointwise [cin][cout]; for block 0 conv 0: [3][3][3][cout]
		std::vector<float> bias; // [cout]
	};
	std::array<std::array<Conv, 4>, kNumDenseBlocks> convs_;
	std::vector<float> fcWeights_; // [256][136]
	std::vector<float> fcBias_;
	std::vector<float> buf_[5];
};

// Integer network: int8 weights with per-channel scales, int16 activations, int32 accumulators
// (terms in kernels.hpp). All buffers are planned at load; run() allocates nothing.
class LandmarkNetS8
{
public:
	static Result<std::unique_ptr<LandmarkNetS8>> load(const ModelFile &model, const KernelSet &kernels);

	const KernelSet &kernels() const noexcept { return *kernels_; }
	// real input value = inputScale · q.
	float inputScale() const noexcept { return inputScale_; }
	// The arena slot run() reads: [112][112][3] int16.
	std::int16_t *input() noexcept { return input_; }
	// Quantises normalised float input into input().
	void setInput(const float *normalised) noexcept;
	void run(float *out) noexcept;

private:
	struct Conv {
		std::vector<std::int16_t> depthwise; // packed by the kernel set
		std::vector<float> depthwiseMult;
		std::vector<std::int16_t> weights; // packed pointwise (or im2col for block 0 conv 0)
		std::vector<std::int32_t> bias;
		std::vector<float> mult;
	};
	const KernelSet *kernels_ = nullptr;
	float inputScale_ = 1.0f;
	std::array<std::array<Conv, 4>, kNumDenseBlocks> convs_;
	float poolMult_ = 1.0f;
	std::vector<std::int16_t> fcWeights_;
	std::vector<std::int32_t> fcBias_;
	std::vector<float> fcScales_;
	std::vector<std::int16_t> arena_;
	std::int16_t *input_ = nullptr;
	std::int16_t *slot_[4] = {};
};

// Tensor names of the quantised network in our model files.
std::string quantName(int block, int conv, const char *what);

} // namespace moodcam::nn
