// The int8-weight ops of the landmark and face detector networks, one table per code path.
//
// Quantisation terms (used by every op and path):
//   activation   real = s_a · q,  q int16 (symmetric, zero point 0), one scale s_a per tensor
//   weight       real = s_w[c] · q, q int8 in [-127, 127], one scale per output channel c
//                (per input channel for depthwise, where input and output channel coincide)
//   bias         q_b[c] = round(b[c] / (s_in · s_w[c])), int32, added to the accumulator
//   accumulator  int32: Σ q_in · q_w + q_b. The converter bounds |q_b| ≤ 2^30, and
//                256 · 32767 · 127 < 2^30, so no sum overflows.
//   requantise   M[c] = s_in · s_w[c] / s_out (float32, computed once at load);
//                q_out = roundHalfEven(clamp(float(acc) · M[c], lo, 32767)), lo = 0 with a fused
//                ReLU, else -32768. One float multiply, so every path rounds identically
//                (IEEE single precision, round-to-nearest-even conversion).
//   add          q = saturate16(q_a + q_b) with equal scales; the optional second output is max(q, 0).
//   fc output    real = float(acc) · (s_in · s_w[c]) in float32.
//   leaky        leaky(q) = q for q ≥ 0, else (q · 3277 + 2^14) >> 15 (arithmetic shift): slope
//                3277 / 2^15 ≈ 0.1, rounded half up, at the tensor's own scale. It is monotonic, so it
//                commutes with max pooling and the detector pools first.
//   accumulator bound, detector: cin ≤ 512 with |q_b| ≤ 2^24, so 512 · 32767 · 127 + 2^24 < 2^31.
// All tensors are NHWC with channels innermost. 3×3 ops use TensorFlow "same" padding: stride 1
// pads one pixel on each side; stride 2 on an even size pads one pixel at the bottom/right only.
//
// Weights are packed once at load by the path's own pack functions (layouts differ per path);
// the kernels then read only packed weights. Every path is bit-exact with the reference.
#pragma once

#include <cstddef>
#include <cstdint>

namespace moodcam::nn {

struct KernelSet {
	const char *name;

	// Pointwise 1×1 (also the fully connected layer and the 3×3 stride-2 input conv as im2col).
	// w: int8 [cout][cin]; cout a multiple of 8.
	std::size_t (*pointwisePackedSize)(int cout, int cin);
	void (*packPointwise)(const std::int8_t *w, int cout, int cin, std::int16_t *packed);
	// Depthwise 3×3: w int8 [9][c] (tap = ky·3 + kx); c a multiple of 16.
	std::size_t (*depthwisePackedSize)(int c);
	void (*packDepthwise)(const std::int8_t *w, int c, std::int16_t *packed);

	// out[p][n] = requant(Σ_k in[p][k] · w[n][k] + bias[n]) for p < pixels.
	void (*pointwiseConvS16)(const std::int16_t *in, int pixels, int cin, const std::int16_t *packed, const std::int32_t *bias,
				 int cout, const float *multipliers, bool relu, std::int16_t *out);
	// 3×3 conv, stride 2, 3 input channels, "same" padding: in [h][w][3] → out [h/2][w/2][cout].
	// packed: packPointwise of the int8 [cout][27] weights, k = (ky·3 + kx)·3 + ci.
	void (*conv3x3S2S16)(const std::int16_t *in, int h, int w, const std::int16_t *packed, const std::int32_t *bias, int cout,
			     const float *multipliers, bool relu, std::int16_t *out);
	// Depthwise 3×3, stride 1 or 2, no bias: in [h][w][c] → out [ho][wo][c].
	void (*depthwiseConv3x3S16)(const std::int16_t *in, int h, int w, int c, int stride, const std::int16_t *packed,
				    const float *multipliers, std::int16_t *out);
	// sum = saturate16(a + b); reluSum (may be null) = max(sum, 0). sum may alias a or b.
	void (*addS16)(const std::int16_t *a, const std::int16_t *b, std::size_t n, std::int16_t *sum, std::int16_t *reluSum);
	// out[c] = requant(Σ_p in[p][c]) with one multiplier for all channels.
	void (*globalAvgPoolS16)(const std::int16_t *in, int pixels, int c, float multiplier, std::int16_t *out);
	// out[n] = float(Σ_k in[k] · w[n][k] + bias[n]) · scales[n].
	void (*fullyConnectedS16)(const std::int16_t *in, int cin, const std::int16_t *packed, const std::int32_t *bias, int cout,
				  const float *scales, float *out);

	// Face detector ops.
	// 3×3 conv, stride 1, 3 input channels, "valid" (no padding), no activation:
	// in [h][w][3] → out [h-2][w-2][cout]; packed as for conv3x3S2S16 (k = (ky·3 + kx)·3 + ci).
	void (*conv3x3ValidS16)(const std::int16_t *in, int h, int w, const std::int16_t *packed, const std::int32_t *bias, int cout,
				const float *multipliers, std::int16_t *out);
	// Max pool 2×2, stride 1 or 2, TF "same": out [ho][wo][c], ho = ceil(h / stride); the window
	// of out (y, x) starts at (y·stride, x·stride) and skips rows/columns past the edge. With
	// leaky, leaky() of the maximum. c a multiple of 16.
	void (*maxPool2x2S16)(const std::int16_t *in, int h, int w, int c, int stride, bool leaky, std::int16_t *out);
};

const KernelSet &referenceKernels() noexcept;
// Null when this build or this CPU has no such path.
const KernelSet *avx2Kernels() noexcept;
const KernelSet *neonKernels() noexcept;
// The fastest path this CPU runs.
const KernelSet &bestKernels() noexcept;

// Scalar helpers shared by the reference and the tails of the fast paths.
inline std::int16_t saturate16(std::int32_t v) noexcept { return static_cast<std::int16_t>(v < -32768 ? -32768 : (v > 32767 ? 32767 : v)); }

std::int16_t requantize(std::int32_t acc, float multiplier, bool relu) noexcept;

inline std::int16_t leaky16(std::int16_t q) noexcept
{
	return q >= 0 ? q : static_cast<std::int16_t>((static_cast<std::int32_t>(q) * 3277 + (1 << 14)) >> 15);
}

} // namespace moodcam::nn
