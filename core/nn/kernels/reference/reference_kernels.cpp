// The naive definition of every network op; the fast paths are tested against it.
#include "core/nn/kernels/kernels.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam::nn {

std::int16_t requantize(std::int32_t acc, float multiplier, bool relu) noexcept
{
	float r = static_cast<float>(acc) * multiplier;
	const float lo = relu ? 0.0f : -32768.0f;
	r = r < lo ? lo : (r > 32767.0f ? 32767.0f : r);
	return static_cast<std::int16_t>(std::nearbyint(r)); // default rounding: to nearest, ties to even
}

namespace {

std::size_t pointwisePackedSize(int cout, int cin) { return static_cast<std::size_t>(cout) * cin; }

void packPointwise(const std::int8_t *w, int cout, int cin, std::int16_t *packed)
{
	for (int i = 0; i < cout * cin; ++i)
		packed[i] = w[i];
}

std::size_t depthwisePackedSize(int c) { return static_cast<std::size_t>(9) * c; }

void packDepthwise(const std::int8_t *w, int c, std::int16_t *packed)
{
	for (int i = 0; i < 9 * c; ++i)
		packed[i] = w[i];
}

void pointwiseConvS16(const std::int16_t *in, int pixels, int cin, const std::int16_t *w, const std::int32_t *bias, int cout,
		      const float *multipliers, bool relu, std::int16_t *out)
{
	for (int p = 0; p < pixels; ++p) {
		const std::int16_t *x = in + static_cast<std::size_t>(p) * cin;
		for (int n = 0; n < cout; ++n) {
			std::int32_t acc = bias[n];
			for (int k = 0; k < cin; ++k)
				acc += static_cast<std::int32_t>(x[k]) * w[n * cin + k];
			out[static_cast<std::size_t>(p) * cout + n] = requantize(acc, multipliers[n], relu);
		}
	}
}

// TF "same": stride 1 pads 1 before; stride 2 on an even size pads 0 before (1 after).
int padBefore(int stride) { return stride == 1 ? 1 : 0; }

void conv3x3S2S16(const std::int16_t *in, int h, int w, const std::int16_t *wt, const std::int32_t *bias, int cout,
		  const float *multipliers, bool relu, std::int16_t *out)
{
	const int ho = h / 2, wo = w / 2;
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x)
			for (int n = 0; n < cout; ++n) {
				std::int32_t acc = bias[n];
				for (int ky = 0; ky < 3; ++ky)
					for (int kx = 0; kx < 3; ++kx) {
						const int iy = 2 * y + ky, ix = 2 * x + kx;
						if (iy >= h || ix >= w)
							continue;
						for (int ci = 0; ci < 3; ++ci)
							acc += static_cast<std::int32_t>(in[(iy * w + ix) * 3 + ci]) *
							       wt[n * 27 + (ky * 3 + kx) * 3 + ci];
					}
				out[(y * wo + x) * cout + n] = requantize(acc, multipliers[n], relu);
			}
}

void depthwiseConv3x3S16(const std::int16_t *in, int h, int w, int c, int stride, const std::int16_t *wt, const float *multipliers,
			 std::int16_t *out)
{
	const int ho = stride == 1 ? h : h / 2, wo = stride == 1 ? w : w / 2, pad = padBefore(stride);
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x)
			for (int ch = 0; ch < c; ++ch) {
				std::int32_t acc = 0;
				for (int ky = 0; ky < 3; ++ky)
					for (int kx = 0; kx < 3; ++kx) {
						const int iy = y * stride - pad + ky, ix = x * stride - pad + kx;
						if (iy < 0 || iy >= h || ix < 0 || ix >= w)
							continue;
						acc += static_cast<std::int32_t>(in[(static_cast<std::size_t>(iy) * w + ix) * c + ch]) *
						       wt[(ky * 3 + kx) * c + ch];
					}
				out[(static_cast<std::size_t>(y) * wo + x) * c + ch] = requantize(acc, multipliers[ch], false);
			}
}

void addS16(const std::int16_t *a, const std::int16_t *b, std::size_t n, std::int16_t *sum, std::int16_t *reluSum)
{
	for (std::size_t i = 0; i < n; ++i) {
		const std::int16_t s = saturate16(static_cast<std::int32_t>(a[i]) + b[i]);
		sum[i] = s;
		if (reluSum)
			reluSum[i] = s < 0 ? 0 : s;
	}
}

void globalAvgPoolS16(const std::int16_t *in, int pixels, int c, float multiplier, std::int16_t *out)
{
	for (int ch = 0; ch < c; ++ch) {
		std::int32_t acc = 0;
		for (int p = 0; p < pixels; ++p)
			acc += in[p * c + ch];
		out[ch] = requantize(acc, multiplier, false);
	}
}

void fullyConnectedS16(const std::int16_t *in, int cin, const std::int16_t *w, const std::int32_t *bias, int cout, const float *scales,
		       float *out)
{
	for (int n = 0; n < cout; ++n) {
		std::int32_t acc = bias[n];
		for (int k = 0; k < cin; ++k)
			acc += static_cast<std::int32_t>(in[k]) * w[n * cin + k];
		out[n] = static_cast<float>(acc) * scales[n];
	}
}

void conv3x3ValidS16(const std::int16_t *in, int h, int w, const std::int16_t *wt, const std::int32_t *bias, int cout,
		     const float *multipliers, std::int16_t *out)
{
	const int ho = h - 2, wo = w - 2;
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x)
			for (int n = 0; n < cout; ++n) {
				std::int32_t acc = bias[n];
				for (int ky = 0; ky < 3; ++ky)
					for (int kx = 0; kx < 3; ++kx)
						for (int ci = 0; ci < 3; ++ci)
							acc += static_cast<std::int32_t>(in[((y + ky) * w + x + kx) * 3 + ci]) *
							       wt[n * 27 + (ky * 3 + kx) * 3 + ci];
				out[(static_cast<std::size_t>(y) * wo + x) * cout + n] = requantize(acc, multipliers[n], false);
			}
}

void maxPool2x2S16(const std::int16_t *in, int h, int w, int c, int stride, bool leaky, std::int16_t *out)
{
	const int ho = (h + stride - 1) / stride, wo = (w + stride - 1) / stride;
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x)
			for (int ch = 0; ch < c; ++ch) {
				std::int16_t m = -32768;
				for (int dy = 0; dy < 2; ++dy)
					for (int dx = 0; dx < 2; ++dx) {
						const int iy = y * stride + dy, ix = x * stride + dx;
						if (iy < h && ix < w)
							m = std::max(m, in[(static_cast<std::size_t>(iy) * w + ix) * c + ch]);
					}
				out[(static_cast<std::size_t>(y) * wo + x) * c + ch] = leaky ? leaky16(m) : m;
			}
}

const KernelSet kReference {
	"reference",   pointwisePackedSize, packPointwise, depthwisePackedSize, packDepthwise,	   pointwiseConvS16,
	conv3x3S2S16,  depthwiseConv3x3S16, addS16,	   globalAvgPoolS16,	fullyConnectedS16, conv3x3ValidS16,
	maxPool2x2S16,
};

} // namespace

const KernelSet &referenceKernels() noexcept { return kReference; }

const KernelSet &bestKernels() noexcept
{
	if (const KernelSet *k = neonKernels())
		return *k;
	if (const KernelSet *k = avx2Kernels())
		return *k;
	return kReference;
}

} // namespace moodcam::nn
