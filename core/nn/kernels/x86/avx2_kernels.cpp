// AVX2 path of the network ops: 16-bit pairs through vpmaddwd, the same requantisation as
// the reference (one float multiply, clamp, round-half-even conversion), so results are bit-exact.
// This file alone is built with -mavx2; the table is offered only when the CPU reports AVX2.
#include "core/nn/kernels/kernels.hpp"
#include "core/nn/kernels/patch.hpp"

#if defined(__x86_64__) && defined(MOODCAM_NN_AVX2)
#include <immintrin.h>

#include <cstring>

namespace moodcam::nn {

namespace {

// Pointwise packing: element (n, k) at ((n/8)·kp + k/2)·16 + (n%8)·2 + k%2, kp = ceil(cin/2); zero
// past cin. One 256-bit load then holds the weights of 8 output channels for an input pair.
int pairs(int cin) { return (cin + 1) / 2; }

std::size_t pointwisePackedSize(int cout, int cin) { return static_cast<std::size_t>(cout / 8) * pairs(cin) * 16; }

void packPointwise(const std::int8_t *w, int cout, int cin, std::int16_t *packed)
{
	const int kp = pairs(cin);
	std::memset(packed, 0, pointwisePackedSize(cout, cin) * sizeof(std::int16_t));
	for (int n = 0; n < cout; ++n)
		for (int k = 0; k < cin; ++k)
			packed[((n / 8) * kp + k / 2) * 16 + (n % 8) * 2 + k % 2] = w[n * cin + k];
}

// Depthwise packing per group of 16 channels and tap pair t (taps 2t, 2t+1; pair 4 = tap 8 and
// zero): two vectors laid out as _mm256_unpacklo/hi_epi16 interleave the inputs of those taps.
std::size_t depthwisePackedSize(int c) { return static_cast<std::size_t>(c / 16) * 5 * 2 * 16; }

void packDepthwise(const std::int8_t *w, int c, std::int16_t *packed)
{
	for (int g = 0; g < c / 16; ++g)
		for (int t = 0; t < 5; ++t)
			for (int half = 0; half < 2; ++half) {
				std::int16_t *v = packed + ((g * 5 + t) * 2 + half) * 16;
				for (int lane = 0; lane < 2; ++lane)
					for (int i = 0; i < 4; ++i) {
						const int ch = g * 16 + lane * 8 + half * 4 + i;
						const int t0 = 2 * t, t1 = 2 * t + 1;
						v[lane * 8 + i * 2] = w[t0 * c + ch];
						v[lane * 8 + i * 2 + 1] = t1 < 9 ? w[t1 * c + ch] : 0;
					}
			}
}

inline __m256i broadcastPair(const std::int16_t *x)
{
	std::int32_t v;
	std::memcpy(&v, x, sizeof v);
	return _mm256_set1_epi32(v);
}

// acc[p][j] += Σ_k x[p][k] · w[block0 + j][k] for P pixels and B blocks of 8 output channels.
template <int P, int B> inline void dotBlocks(const std::int16_t *const *x, int kp, const std::int16_t *w, __m256i (&acc)[P][B])
{
	for (int kk = 0; kk < kp; ++kk) {
		__m256i a[P];
		for (int p = 0; p < P; ++p)
			a[p] = broadcastPair(x[p] + 2 * kk);
		for (int j = 0; j < B; ++j) {
			const __m256i wv =
				_mm256_loadu_si256(reinterpret_cast<const __m256i *>(w + (static_cast<std::size_t>(j) * kp + kk) * 16));
			for (int p = 0; p < P; ++p)
				acc[p][j] = _mm256_add_epi32(acc[p][j], _mm256_madd_epi16(a[p], wv));
		}
	}
}

inline __m256i requant8(__m256i acc, __m256 mult, __m256 lo)
{
	__m256 r = _mm256_mul_ps(_mm256_cvtepi32_ps(acc), mult);
	r = _mm256_min_ps(_mm256_max_ps(r, lo), _mm256_set1_ps(32767.0f));
	return _mm256_cvtps_epi32(r);
}

inline void store8(std::int16_t *out, __m256i q)
{
	const __m128i v = _mm_packs_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
	_mm_storeu_si128(reinterpret_cast<__m128i *>(out), v);
}

// One pass of P pixels over B blocks starting at output channel n.
template <int P, int B>
inline void pointwisePass(const std::int16_t *const *x, std::int16_t *const *out, int kp, const std::int16_t *packed,
			  const std::int32_t *bias, const float *mult, int n, __m256 lo)
{
	__m256i acc[P][B];
	for (int j = 0; j < B; ++j) {
		const __m256i b = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(bias + n + 8 * j));
		for (int p = 0; p < P; ++p)
			acc[p][j] = b;
	}
	dotBlocks<P, B>(x, kp, packed + static_cast<std::size_t>(n / 8) * kp * 16, acc);
	for (int j = 0; j < B; ++j) {
		const __m256 m = _mm256_loadu_ps(mult + n + 8 * j);
		for (int p = 0; p < P; ++p)
			store8(out[p] + n + 8 * j, requant8(acc[p][j], m, lo));
	}
}

template <int P>
void pointwisePixels(const std::int16_t *const *x, std::int16_t *const *out, int cin, const std::int16_t *packed, const std::int32_t *bias,
		     int cout, const float *mult, __m256 lo)
{
	const int kp = pairs(cin);
	int n = 0;
	for (; n + 32 <= cout; n += 32)
		pointwisePass<P, 4>(x, out, kp, packed, bias, mult, n, lo);
	for (; n + 16 <= cout; n += 16)
		pointwisePass<P, 2>(x, out, kp, packed, bias, mult, n, lo);
	for (; n < cout; n += 8)
		pointwisePass<P, 1>(x, out, kp, packed, bias, mult, n, lo);
}

void pointwiseConvS16(const std::int16_t *in, int pixels, int cin, const std::int16_t *packed, const std::int32_t *bias, int cout,
		      const float *multipliers, bool relu, std::int16_t *out)
{
	const __m256 lo = _mm256_set1_ps(relu ? 0.0f : -32768.0f);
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
	const __m256 lo = _mm256_set1_ps(relu ? 0.0f : -32768.0f);
	const int ho = h / 2, wo = w / 2;
	alignas(32) std::int16_t patch[2][32];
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

alignas(32) const std::int16_t kZeros[256] = {};

void depthwiseConv3x3S16(const std::int16_t *in, int h, int w, int c, int stride, const std::int16_t *packed, const float *multipliers,
			 std::int16_t *out)
{
	const int ho = stride == 1 ? h : h / 2, wo = stride == 1 ? w : w / 2, pad = stride == 1 ? 1 : 0;
	const __m256 lo = _mm256_set1_ps(-32768.0f);
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x) {
			const std::int16_t *tap[10];
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx) {
					const int iy = y * stride - pad + ky, ix = x * stride - pad + kx;
					const bool inside = iy >= 0 && iy < h && ix >= 0 && ix < w;
					tap[ky * 3 + kx] = inside ? in + (static_cast<std::size_t>(iy) * w + ix) * c : kZeros;
				}
			tap[9] = kZeros;
			std::int16_t *o = out + (static_cast<std::size_t>(y) * wo + x) * c;
			for (int g = 0; g < c / 16; ++g) {
				const int ch = g * 16;
				__m256i accLo = _mm256_setzero_si256(), accHi = _mm256_setzero_si256();
				const std::int16_t *wg = packed + static_cast<std::size_t>(g) * 5 * 2 * 16;
				for (int t = 0; t < 5; ++t) {
					const int t1 = 2 * t + 1;
					const __m256i a = _mm256_loadu_si256(
						reinterpret_cast<const __m256i *>(tap[2 * t] + (tap[2 * t] == kZeros ? 0 : ch)));
					const __m256i b = _mm256_loadu_si256(
						reinterpret_cast<const __m256i *>(tap[t1] + (tap[t1] == kZeros ? 0 : ch)));
					const __m256i wl = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(wg + (t * 2) * 16));
					const __m256i wh = _mm256_loadu_si256(reinterpret_cast<const __m256i *>(wg + (t * 2 + 1) * 16));
					accLo = _mm256_add_epi32(accLo, _mm256_madd_epi16(_mm256_unpacklo_epi16(a, b), wl));
					accHi = _mm256_add_epi32(accHi, _mm256_madd_epi16(_mm256_unpackhi_epi16(a, b), wh));
				}
				// accLo holds channels 0-3 | 8-11, accHi 4-7 | 12-15; packs restores the order.
				const float *m = multipliers + ch;
				const __m256 mLo = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(m)), _mm_loadu_ps(m + 8), 1);
				const __m256 mHi =
					_mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(m + 4)), _mm_loadu_ps(m + 12), 1);
				const __m256i q = _mm256_packs_epi32(requant8(accLo, mLo, lo), requant8(accHi, mHi, lo));
				_mm256_storeu_si256(reinterpret_cast<__m256i *>(o + ch), q);
			}
		}
}

void addS16(const std::int16_t *a, const std::int16_t *b, std::size_t n, std::int16_t *sum, std::int16_t *reluSum)
{
	const __m256i zero = _mm256_setzero_si256();
	std::size_t i = 0;
	for (; i + 16 <= n; i += 16) {
		const __m256i s = _mm256_adds_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i *>(a + i)),
						    _mm256_loadu_si256(reinterpret_cast<const __m256i *>(b + i)));
		_mm256_storeu_si256(reinterpret_cast<__m256i *>(sum + i), s);
		if (reluSum)
			_mm256_storeu_si256(reinterpret_cast<__m256i *>(reluSum + i), _mm256_max_epi16(s, zero));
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
	const __m256 m = _mm256_set1_ps(multiplier), lo = _mm256_set1_ps(-32768.0f);
	int ch = 0;
	for (; ch + 8 <= c; ch += 8) {
		__m256i acc = _mm256_setzero_si256();
		for (int p = 0; p < pixels; ++p)
			acc = _mm256_add_epi32(acc,
					       _mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i *>(in + p * c + ch))));
		store8(out + ch, requant8(acc, m, lo));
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
	const int kp = pairs(cin);
	const std::int16_t *x[1] = { in };
	for (int n = 0; n < cout; n += 8) {
		__m256i acc[1][1] = { { _mm256_loadu_si256(reinterpret_cast<const __m256i *>(bias + n)) } };
		dotBlocks<1, 1>(x, kp, packed + static_cast<std::size_t>(n / 8) * kp * 16, acc);
		_mm256_storeu_ps(out + n, _mm256_mul_ps(_mm256_cvtepi32_ps(acc[0][0]), _mm256_loadu_ps(scales + n)));
	}
}

// The 27 inputs under output pixel (y, x) of the "valid" 3×3 conv: three runs of 9 contiguous
// values (kx, channel), one per kernel row; patch[27] = 0 pairs the last value.
inline void gatherValidPatch(const std::int16_t *in, int w, int y, int x, std::int16_t *patch)
{
	for (int ky = 0; ky < 3; ++ky)
		std::memcpy(patch + ky * 9, in + (static_cast<std::size_t>(y + ky) * w + x) * 3, 9 * sizeof(std::int16_t));
	patch[27] = 0;
}

void conv3x3ValidS16(const std::int16_t *in, int h, int w, const std::int16_t *packed, const std::int32_t *bias, int cout,
		     const float *multipliers, std::int16_t *out)
{
	constexpr int kP = 4;
	const __m256 lo = _mm256_set1_ps(-32768.0f);
	const int ho = h - 2, wo = w - 2;
	alignas(32) std::int16_t patch[kP][32];
	for (int y = 0; y < ho; ++y) {
		std::int16_t *row = out + static_cast<std::size_t>(y) * wo * cout;
		int x = 0;
		for (; x + kP <= wo; x += kP) {
			const std::int16_t *xs[kP];
			std::int16_t *o[kP];
			for (int p = 0; p < kP; ++p) {
				gatherValidPatch(in, w, y, x + p, patch[p]);
				xs[p] = patch[p];
				o[p] = row + static_cast<std::size_t>(x + p) * cout;
			}
			pointwisePixels<kP>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
		for (; x < wo; ++x) {
			gatherValidPatch(in, w, y, x, patch[0]);
			const std::int16_t *xs[1] = { patch[0] };
			std::int16_t *o[1] = { row + static_cast<std::size_t>(x) * cout };
			pointwisePixels<1>(xs, o, 27, packed, bias, cout, multipliers, lo);
		}
	}
}

// leaky16 as max(q, mulhrs(q, 3277)): vpmulhrsw is (q · 3277 + 2^14) >> 15, which is ≤ q for
// q ≥ 0 and > q for q < 0.
inline __m256i leaky16x16(__m256i v) { return _mm256_max_epi16(v, _mm256_mulhrs_epi16(v, _mm256_set1_epi16(3277))); }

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
			for (int ch = 0; ch < c; ch += 16) {
				const __m256i m =
					_mm256_max_epi16(_mm256_max_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i *>(a + ch)),
									  _mm256_loadu_si256(reinterpret_cast<const __m256i *>(b + ch))),
							 _mm256_max_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i *>(d + ch)),
									  _mm256_loadu_si256(reinterpret_cast<const __m256i *>(e + ch))));
				_mm256_storeu_si256(reinterpret_cast<__m256i *>(o + ch), leaky ? leaky16x16(m) : m);
			}
		}
	}
}

const KernelSet kAvx2 {
	"avx2",	       pointwisePackedSize, packPointwise, depthwisePackedSize, packDepthwise,	   pointwiseConvS16,
	conv3x3S2S16,  depthwiseConv3x3S16, addS16,	   globalAvgPoolS16,	fullyConnectedS16, conv3x3ValidS16,
	maxPool2x2S16,
};

} // namespace

const KernelSet *avx2Kernels() noexcept { return __builtin_cpu_supports("avx2") ? &kAvx2 : nullptr; }

} // namespace moodcam::nn

#else

namespace moodcam::nn {
const KernelSet *avx2Kernels() noexcept { return nullptr; }
} // namespace moodcam::nn

#endif
