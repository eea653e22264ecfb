// face-api's TinyFaceDetector (a tiny-YOLOv2 with separable convolutions): a float implementation for
// checks and calibration, and the int8-weight, int16-activation implementation the box runs.
//
// Input: the search region padded at the bottom/right to a square, resized to S×S (S a multiple of
// 32) RGB, normalised ((v − mean) / 255), NHWC; the net also runs on the top H×W part of that square
// (H, W multiples of 32) when the rest is padding. Layers (cout; spatial size for S = 416):
//   conv0  3×3 "valid" conv 3→16 + bias, leaky 0.1, max pool 2×2/2 "same"          416 → 414 → 207
//   conv1..conv5  pad 1, depthwise 3×3, pointwise + bias, leaky 0.1, max pool 2×2 "same"
//          (stride 2, after conv5 stride 1)      16→32, 32→64, 64→128, 128→256, 256→512; 207 → 13
//   conv8  1×1 512→25 + bias: per cell and anchor a (5 anchors) [tx, ty, tw, th, score] at 5a.
// Decoding (see core/face/cnn_face_detector.cpp) follows face-api's extractBoxes.
#pragma once

#include "core/base/status.hpp"
#include "core/nn/kernels/kernels.hpp"
#include "core/nn/model_file.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

namespace moodcam::nn {

inline constexpr float kDetectorMeanRgb[3] = { 117.001f, 114.697f, 97.404f };
inline constexpr int kDetectorConvs = 6; // conv0..conv5; conv8 is the head
inline constexpr int kDetectorChannels[kDetectorConvs + 1] = { 3, 16, 32, 64, 128, 256, 512 };
inline constexpr int kDetectorAnchors = 5;
inline constexpr int kDetectorBoxValues = 5;
inline constexpr int kDetectorOutputs = kDetectorAnchors * kDetectorBoxValues; // 25
// Head outputs per cell in run()'s output: 25 padded to a multiple of 8 (the kernels' block).
inline constexpr int kDetectorOutputStride = 32;
inline constexpr int kDetectorCellPixels = 32; // input pixels per output cell

// Spatial sizes through the net for an H×W input.
struct DetectorShape {
	int h[kDetectorConvs + 1] = {}; // h[0] = conv0 output, h[i] = input of conv i (i ≥ 1), h[6] = cells
	int w[kDetectorConvs + 1] = {};

	static DetectorShape of(int inputH, int inputW) noexcept;
	int cellsH() const noexcept { return h[kDetectorConvs]; }
	int cellsW() const noexcept { return w[kDetectorConvs]; }
};

// True when H×W is a size the net runs at: multiples of 32, 64..1024.
bool validDetectorInput(int inputH, int inputW) noexcept;

// Largest |value| of each tensor the int8 network quantises, gathered by the float network.
struct DetectorRanges {
	float conv[kDetectorConvs] = {}; // pre-activation outputs of conv0..conv5 (pooled and leaky keep the scale)
	float depthwise[kDetectorConvs] = {}; // depthwise outputs of conv1..conv5 ([0] unused)

	void merge(const DetectorRanges &o);
};

// The box anchors (in cells) stored in the model file; load() of either network checks them.
using DetectorAnchors = std::array<std::array<float, 2>, kDetectorAnchors>;
Result<DetectorAnchors> readDetectorAnchors(const ModelFile &model);

// Float network with face-api's tensor names and layouts (filters HWIO).
class FaceDetectorNetF32
{
public:
	static Result<FaceDetectorNetF32> load(const ModelFile &model);

	// input [h][w][3] normalised; out [cellsH·cellsW][kDetectorOutputStride] (first 25 used).
	// Grows its scratch buffers as needed. ranges, when given, is widened to cover this run.
	void run(const float *input, int h, int w, float *out, DetectorRanges *ranges = nullptr);

private:
	struct Conv {
		std::vector<float> depthwise; // [3][3][cin]
		std::vector<float> weights; // pointwise [cin][cout]; conv0: [3][3][3][16]
		std::vector<float> bias;
	};
	std::array<Conv, kDetectorConvs> convs_;
	std::vector<float> headWeights_; // [512][25]
	std::vector<float> headBias_;
	std::vector<float> a_, b_, c_;
};

// Integer network (terms in kernels.hpp). All buffers are planned at load for inputs up to
// maxH×maxW; run() allocates nothing.
class FaceDetectorNetS8
{
public:
	static Result<std::unique_ptr<FaceDetectorNetS8>> load(const ModelFile &model, const KernelSet &kernels, int maxH, int maxW);

	const KernelSet &kernels() const noexcept { return *kernels_; }
	// real input value = inputScale · q.
	float inputScale() const noexcept { return inputScale_; }
	// The arena slot run() reads: [h][w][3] int16 for the h, w given to run().
	std::int16_t *input() noexcept { return input_; }
	int maxH() const noexcept { return maxH_; }
	int maxW() const noexcept { return maxW_; }
	// h ≤ maxH, w ≤ maxW and validDetectorInput(h, w); out as FaceDetectorNetF32::run.
	void run(int h, int w, float *out) noexcept;

private:
	struct Conv {
		std::vector<std::int16_t> depthwise; // packed by the kernel set (conv1..conv5)
		std::vector<float> depthwiseMult;
		std::vector<std::int16_t> weights; // packed pointwise (conv0: im2col [16][27])
		std::vector<std::int32_t> bias;
		std::vector<float> mult;
	};
	const KernelSet *kernels_ = nullptr;
	float inputScale_ = 1.0f;
	int maxH_ = 0, maxW_ = 0;
	std::array<Conv, kDetectorConvs> convs_;
	std::vector<std::int16_t> headWeights_;
	std::vector<std::int32_t> headBias_;
	std::vector<float> headScales_;
	std::vector<std::int16_t> arena_;
	std::int16_t *input_ = nullptr;
	std::int16_t *conv_ = nullptr, *pooled_ = nullptr, *dw_ = nullptr;
};

// Tensor names of the quantised detector in our model files: "q/conv<i>/<what>".
std::string detectorQuantName(int conv, const char *what);

} // namespace moodcam::nn
