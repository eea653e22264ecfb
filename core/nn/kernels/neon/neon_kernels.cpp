// NEON path of the network ops (aarch64): 16×16→32-bit multiply-accumulate, the same
// requantisation as the reference (one float multiply, clamp, round-half-even), so bit-exact.
#include "core/nn/kernels/kernels.hpp"
#include "core/nn/kernels/patch.hpp"

#if defined(__aarch64__)
#include <arm_neon.h>

#include <cstring>

namespace moodcam::nn {

namespace {

// Pointwise packing: element (n, k) at ((n/8)·cin + k)·8 + n%8: one 128-bit load holds the weights
// of 8 output channels for one input channel.
std::size_t pointwisePackedSize(int cout, int cin) { return static_cast<std::size_t>(cout) * cin; }

void packPointwise(const std::int8_t *w, int cout, int cin, std::int16_t *packed)
{
	for (int n = 0; n < cout; ++n)
		for (int k = 0; k < cin; ++k)
			packed[((n / 8) * cin + k) * 8 + n % 8] = w[n * cin + k];
}

std::size_t depthwisePackedSize(int c) { return static_cast<std::size_t>(9) * c; }

void packDepthwise(const std::int8_t *w, int c, std::int16_t *packed)
{
	for (int i = 0; i < 9 * c; ++i)
		packed[i] = w[i];
}

inline int16x4_t requant4(int32x4_t acc, float32x4_t mult, float32x4_t lo)
{
	float32x4_t r = vmulq_f32(vcvtq_f32_s32(acc), mult);
	r = vminq_f32(vmaxq_f32(r, lo), vdupq_n_f32(32767.0f));
	return vqmovn_s32(vcvtnq_s32_f32(r));
}

// acc[p][2j], acc[p][2j+1] += Σ_k x[p][k] · w[block0 + j][k] for P pixels and B blocks of 8.
template <int P, int B> inline void dotBlocks(const std::int16_t *const *x, int cin, const std::int16_t *w, int32x4_t (&acc)[P][2 * B])
{
	for (int k = 0; k < cin; ++k) {
		std::int16_t a[P];
		for (int p = 0; p < P; ++p)
			a[p] = x[p][k];
		for (int j = 0; j < B; ++j) {
			const int16x8_t wv = vld1q_s16(w + (static_cast<std::size_t>(j) * cin + k) * 8);
			for (int p = 0; p < P; ++p) {
				acc[p][2 * j] = vmlal_n_s16(acc[p][2 * j], vget_low_s16(wv), a[p]);
				acc[p][2 * j + 1] = vmlal_high_n_s16(acc[p][2 * j + 1], wv, a[p]);
			}
		}
	}
}

template <int P, int B>
inline void pointwisePass(const std::int16_t *const *x, std::int16_t *const *out, int cin, const std::int16_t *packed,
			  const std::int32_t *bias, const float *mult, int n, float32x4_t lo)
{
	int32x4_t acc[P][2 * B];
	for (int j = 0; j < 2 * B; ++j) {
		const int32x4_t b = vld1q_s32(bias + n + 4 * j);
		for (int p = 0; p < P; ++p)
			acc[p][j] = b;
	}
	dotBlocks<P, B>(x, cin, packed + static_cast<std::size_t>(n / 8) * cin * 8, acc);
	for (int j = 0; j < 2 * B; ++j) {
		const float32x4_t m = vld1q_f32(mult + n + 4 * j);
		for (int p = 0; p < P; ++p)
			vst1_s16(out[p] + n + 4 * j, requant4(acc[p][j], m, lo));
	}
}

template <int P>
void pointwisePixels(const std::int16_t *const *x, std::int16_t *const *out, int cin, const std::int16_t *packed, const std::int32_t *bias,
		     int cout, const float *mult, float32x4_t lo)
{
	int n = 0;
	for (; n + 16 <= cout; n += 16)
		pointwisePass<P, 2>(x, out, cin, packed, bias, mult, n, lo);
	for (; n < cout; n += 8)
		pointwisePass<P, 1>(x, out, cin, packed, bias, mult, n, lo);
}

void pointwiseConvS16(const std::int16_t *in, int pixels, int cin, const std::int16_t *packed, const std::int32_t *bias, int cout,
		      const float *multipliers, bool relu, std::int16_t *out)
{
	const float32x4_t lo = vdupq_n_f32(relu ? 0.0f : -32768.0f);
	int p = 0;
	for (; p + 2 <= pixels; p += 2) {
		const std::int16_t *x[2] = { in + static_cast<std::size_t>(p) * cin, in + static_cast<std::size_t>(p + 1) * cin };
		std::int16_t *o[2] = { out + static_cast<std::size_t>(p) * cout, out + static_cast<std::size_t>(p + 1) * cout };
		pointwisePixels<2>(x, o, cin, packed, bias, cout, multipliers, lo);
	}
	for (; p < pixels; ++p) {
		const std::int16_t *x[1] = { in + static_cast<std::size_t>(p) * cin };
		std::int16_t *o[1] = { out + static_cast<std::size_t>(p) * cout };
		pointwisePixels<1>(x, o, cin, packed, bias, cout, multipliers, lo);
	}
}

void conv3x3S2S16(const std::int16_t *in, int h, int w, const std::int16_t *packed, const std::int32_t *bias, int cout,
		  const float *multipliers, bool relu, std::int16_t *out)
{
	const float32x4_t lo = vdupq_n_f32(relu ? 0.0f : -32768.0f);
	const int ho = h / 2, wo = w / 2;
	std::int16_t patch[2][28];
	for (int y = 0; y < ho; ++y) {
		int x = 0;
		for (; x + 2 <= wo; x += 2) {
			gatherPatch(in, h, w, y, x, patch[0]);
			gatherPatch(in, h, w, y, x + 1, patch[1]);
			const std::int16_t *xs[2] = { patch[0], patch[1] };
			std::int16_t *o[2] = { out + static_cast<std::size_t>(y * wo + x) * cout,
					       out + static_cast<std::size_t>(y * wo + x + 1) * cout };
			pointwisePixels<2>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
		for (; x < wo; ++x) {
			gatherPatch(in, h, w, y, x, patch[0]);
			const std::int16_t *xs[1] = { patch[0] };
			std::int16_t *o[1] = { out + static_cast<std::size_t>(y * wo + x) * cout };
			pointwisePixels<1>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
	}
}

void depthwiseConv3x3S16(const std::int16_t *in, int h, int w, int c, int stride, const std::int16_t *packed, const float *multipliers,
			 std::int16_t *out)
{
	const int ho = stride == 1 ? h : h / 2, wo = stride == 1 ? w : w / 2, pad = stride == 1 ? 1 : 0;
	const float32x4_t lo = vdupq_n_f32(-32768.0f);
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x) {
			const std::int16_t *tap[9];
			int taps[9];
			int nTaps = 0;
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx) {
					const int iy = y * stride - pad + ky, ix = x * stride - pad + kx;
					if (iy >= 0 && iy < h && ix >= 0 && ix < w) {
						tap[nTaps] = in + (static_cast<std::size_t>(iy) * w + ix) * c;
						taps[nTaps++] = ky * 3 + kx;
					}
				}
			std::int16_t *o = out + (static_cast<std::size_t>(y) * wo + x) * c;
			for (int ch = 0; ch < c; ch += 8) {
				int32x4_t a0 = vdupq_n_s32(0), a1 = vdupq_n_s32(0);
				for (int t = 0; t < nTaps; ++t) {
					const int16x8_t v = vld1q_s16(tap[t] + ch);
					const int16x8_t wv = vld1q_s16(packed + taps[t] * c + ch);
					a0 = vmlal_s16(a0, vget_low_s16(v), vget_low_s16(wv));
					a1 = vmlal_high_s16(a1, v, wv);
				}
				vst1_s16(o + ch, requant4(a0, vld1q_f32(multipliers + ch), lo));
				vst1_s16(o + ch + 4, requant4(a1, vld1q_f32(multipliers + ch + 4), lo));
			}
		}
}

void addS16(const std::int16_t *a, const std::int16_t *b, std::size_t n, std::int16_t *sum, std::int16_t *reluSum)
{
	const int16x8_t zero = vdupq_n_s16(0);
	std::size_t i = 0;
	for (; i + 8 <= n; i += 8) {
		const int16x8_t s = vqaddq_s16(vld1q_s16(a + i), vld1q_s16(b + i));
		vst1q_s16(sum + i, s);
		if (reluSum)
			vst1q_s16(reluSum + i, vmaxq_s16(s, zero));
	}
	for (; i < n; ++i) {
		const std::int16_t s = saturate16(static_cast<std::int32_t>(a[i]) + b[i]);
		sum[i] = s;
		if (reluSum)
			reluSum[i] = s < 0 ? 0 : s;
	}
}

void globalAvgPoolS16(const std::int16_t *in, int pixels, int c, float multiplier, std::int16_t *out)
{
	const float32x4_t m = vdupq_n_f32(multiplier), lo = vdupq_n_f32(-32768.0f);
	int ch = 0;
	for (; ch + 4 <= c; ch += 4) {
		int32x4_t acc = vdupq_n_s32(0);
		for (int p = 0; p < pixels; ++p)
			acc = vaddw_s16(acc, vld1_s16(in + p * c + ch));
		vst1_s16(out + ch, requant4(acc, m, lo));
	}
	for (; ch < c; ++ch) {
		std::int32_t acc = 0;
		for (int p = 0; p < pixels; ++p)
			acc += in[p * c + ch];
		out[ch] = requantize(acc, multiplier, false);
	}
}

void fullyConnectedS16(const std::int16_t *in, int cin, const std::int16_t *packed, const std::int32_t *bias, int cout, const float *scales,
		       float *out)
{
	const std::int16_t *x[1] = { in };
	for (int n = 0; n < cout; n += 8) {
		int32x4_t acc[1][2] = { { vld1q_s32(bias + n), vld1q_s32(bias + n + 4) } };
		dotBlocks<1, 1>(x, cin, packed + static_cast<std::size_t>(n / 8) * cin * 8, acc);
		vst1q_f32(out + n, vmulq_f32(vcvtq_f32_s32(acc[0][0]), vld1q_f32(scales + n)));
		vst1q_f32(out + n + 4, vmulq_f32(vcvtq_f32_s32(acc[0][1]), vld1q_f32(scales + n + 4)));
	}
}

// The 27 inputs under output pixel (y, x) of the "valid" 3×3 conv: three runs of 9 contiguous
// values (kx, channel), one per kernel row.
inline void gatherValidPatch(const std::int16_t *in, int w, int y, int x, std::int16_t *patch)
{
	for (int ky = 0; ky < 3; ++ky)
		std::memcpy(patch + ky * 9, in + (static_cast<std::size_t>(y + ky) * w + x) * 3, 9 * sizeof(std::int16_t));
	patch[27] = 0;
}

void conv3x3ValidS16(const std::int16_t *in, int h, int w, const std::int16_t *packed, const std::int32_t *bias, int cout,
		     const float *multipliers, std::int16_t *out)
{
	const float32x4_t lo = vdupq_n_f32(-32768.0f);
	const int ho = h - 2, wo = w - 2;
	std::int16_t patch[2][28];
	for (int y = 0; y < ho; ++y) {
		std::int16_t *row = out + static_cast<std::size_t>(y) * wo * cout;
		int x = 0;
		for (; x + 2 <= wo; x += 2) {
			gatherValidPatch(in, w, y, x, patch[0]);
			gatherValidPatch(in, w, y, x + 1, patch[1]);
			const std::int16_t *xs[2] = { patch[0], patch[1] };
			std::int16_t *o[2] = { row + static_cast<std::size_t>(x) * cout, row + static_cast<std::size_t>(x + 1) * cout };
			pointwisePixels<2>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
		for (; x < wo; ++x) {
			gatherValidPatch(in, w, y, x, patch[0]);
			const std::int16_t *xs[1] = { patch[0] };
			std::int16_t *o[1] = { row + static_cast<std::size_t>(x) * cout };
			pointwisePixels<1>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
	}
}

// leaky16 as max(q, vqrdmulh(q, 3277)): that is (q · 3277 + 2^14) >> 15 (no saturation with
// this factor), ≤ q for q ≥ 0 and > q for q < 0.
inline int16x8_t leaky16x8(int16x8_t v) { return vmaxq_s16(v, vqrdmulhq_n_s16(v, 3277)); }

void maxPool2x2S16(const std::int16_t *in, int h, int w, int c, int stride, bool leaky, std::int16_t *out)
{
	const int ho = (h + stride - 1) / stride, wo = (w + stride - 1) / stride;
	for (int y = 0; y < ho; ++y) {
		const int y0 = y * stride, y1 = y0 + 1 < h ? y0 + 1 : y0;
		for (int x = 0; x < wo; ++x) {
			const int x0 = x * stride, x1 = x0 + 1 < w ? x0 + 1 : x0;
			// A window cut by the edge repeats its first row/column: the maximum is unchanged.
			const std::int16_t *a = in + (static_cast<std::size_t>(y0) * w + x0) * c;
			const std::int16_t *b = in + (static_cast<std::size_t>(y0) * w + x1) * c;
			const std::int16_t *d = in + (static_cast<std::size_t>(y1) * w + x0) * c;
			const std::int16_t *e = in + (static_cast<std::size_t>(y1) * w + x1) * c;
			std::int16_t *o = out + (static_cast<std::size_t>(y) * wo + x) * c;
			for (int ch = 0; ch < c; ch += 8) {
				const int16x8_t m = vmaxq_s16(vmaxq_s16(vld1q_s16(a + ch), vld1q_s16(b + ch)),
							      vmaxq_s16(vld1q_s16(d + ch), vld1q_s16(e + ch)));
				vst1q_s16(o + ch, leaky ? leaky16x8(m) : m);
			}
		}
	}
}

const KernelSet kNeon {
	"neon",	       pointwisePackedSize, packPointwise, depthwisePackedSize, packDepthwise,	   pointwiseConvS16,
	conv3x3S2S16,  depthwiseConv3x3S16, addS16,	   globalAvgPoolS16,	fullyConnectedS16, conv3x3ValidS16,
	maxPool2x2S16,
};

} // namespace

const KernelSet *neonKernels() noexcept { return &kNeon; }

} // namespace moodcam::nn

#else

namespace moodcam::nn {
const KernelSet *neonKernels() noexcept { return nullptr; }
} // namespace moodcam::nn

#endif
