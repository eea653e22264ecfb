// Every compiled kernel path is bit-exact with the reference, op by op, on random and extreme data.
#include "core/nn/kernels/kernels.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace moodcam::nn {
namespace {

struct PathCase {
	const char *name;
	const KernelSet *(*get)();
};

void PrintTo(const PathCase &p, std::ostream *os) { *os << p.name; }

const PathCase kPaths[] = { { "avx2", &avx2Kernels }, { "neon", &neonKernels } };

class KernelPathTest : public ::testing::TestWithParam<PathCase>
{
protected:
	void SetUp() override
	{
		fast_ = GetParam().get();
		if (!fast_)
			GTEST_SKIP() << "the " << GetParam().name << " path is not built for this CPU";
	}

	// Mostly moderate values, some at the int16 extremes to exercise saturation.
	std::vector<std::int16_t> activations(std::size_t n, int limit = 32767)
	{
		std::vector<std::int16_t> v(n);
		std::uniform_int_distribution<int> d(-limit, limit), pick(0, 15);
		for (auto &x : v)
			x = static_cast<std::int16_t>(pick(rng_) == 0 ? (pick(rng_) & 1 ? 32767 : -32768) : d(rng_) / 4);
		return v;
	}
	std::vector<std::int8_t> weights(std::size_t n)
	{
		std::vector<std::int8_t> v(n);
		std::uniform_int_distribution<int> d(-127, 127);
		for (auto &x : v)
			x = static_cast<std::int8_t>(d(rng_));
		return v;
	}
	std::vector<std::int32_t> biases(std::size_t n)
	{
		std::vector<std::int32_t> v(n);
		std::uniform_int_distribution<int> d(-(1 << 22), 1 << 22);
		for (auto &x : v)
			x = d(rng_);
		return v;
	}
	// Multipliers spread so outputs land inside, at and beyond the int16 range.
	std::vector<float> multipliers(std::size_t n)
	{
		std::vector<float> v(n);
		std::uniform_real_distribution<float> e(-14.0f, -6.0f);
		for (auto &x : v)
			x = std::exp2(e(rng_));
		return v;
	}

	const KernelSet &ref_ = referenceKernels();
	const KernelSet *fast_ = nullptr;
	std::mt19937 rng_ { 1234 };
};

TEST_P(KernelPathTest, PointwiseMatchesReference)
{
	for (auto [cin, cout, pixels] :
	     { std::tuple { 32, 32, 7 }, { 32, 64, 5 }, { 64, 128, 3 }, { 128, 256, 2 }, { 256, 256, 9 }, { 256, 136, 1 } }) {
		for (bool relu : { false, true }) {
			const auto in = activations(static_cast<std::size_t>(pixels) * cin);
			const auto w = weights(static_cast<std::size_t>(cout) * cin);
			const auto bias = biases(cout);
			const auto mult = multipliers(cout);
			std::vector<std::int16_t> pr(ref_.pointwisePackedSize(cout, cin)), pf(fast_->pointwisePackedSize(cout, cin));
			ref_.packPointwise(w.data(), cout, cin, pr.data());
			fast_->packPointwise(w.data(), cout, cin, pf.data());
			std::vector<std::int16_t> a(static_cast<std::size_t>(pixels) * cout), b(a.size(), 7);
			ref_.pointwiseConvS16(in.data(), pixels, cin, pr.data(), bias.data(), cout, mult.data(), relu, a.data());
			fast_->pointwiseConvS16(in.data(), pixels, cin, pf.data(), bias.data(), cout, mult.data(), relu, b.data());
			ASSERT_EQ(a, b) << "cin " << cin << " cout " << cout << " relu " << relu;
		}
	}
}

TEST_P(KernelPathTest, Conv3x3Stride2MatchesReference)
{
	for (int size : { 112, 10, 6 }) {
		const auto in = activations(static_cast<std::size_t>(size) * size * 3);
		const auto w = weights(32 * 27);
		const auto bias = biases(32);
		const auto mult = multipliers(32);
		std::vector<std::int16_t> pr(ref_.pointwisePackedSize(32, 27)), pf(fast_->pointwisePackedSize(32, 27));
		ref_.packPointwise(w.data(), 32, 27, pr.data());
		fast_->packPointwise(w.data(), 32, 27, pf.data());
		std::vector<std::int16_t> a(static_cast<std::size_t>(size / 2) * (size / 2) * 32), b(a.size(), 7);
		ref_.conv3x3S2S16(in.data(), size, size, pr.data(), bias.data(), 32, mult.data(), true, a.data());
		fast_->conv3x3S2S16(in.data(), size, size, pf.data(), bias.data(), 32, mult.data(), true, b.data());
		ASSERT_EQ(a, b) << "size " << size;
	}
}

TEST_P(KernelPathTest, DepthwiseMatchesReference)
{
	for (auto [size, c] : { std::pair { 56, 32 }, { 28, 64 }, { 14, 128 }, { 7, 256 }, { 4, 16 } }) {
		for (int stride : { 1, 2 }) {
			if (stride == 2 && size % 2)
				continue;
			const auto in = activations(static_cast<std::size_t>(size) * size * c);
			const auto w = weights(9 * static_cast<std::size_t>(c));
			const auto mult = multipliers(c);
			std::vector<std::int16_t> pr(ref_.depthwisePackedSize(c)), pf(fast_->depthwisePackedSize(c));
			ref_.packDepthwise(w.data(), c, pr.data());
			fast_->packDepthwise(w.data(), c, pf.data());
			const int so = stride == 1 ? size : size / 2;
			std::vector<std::int16_t> a(static_cast<std::size_t>(so) * so * c), b(a.size(), 7);
			ref_.depthwiseConv3x3S16(in.data(), size, size, c, stride, pr.data(), mult.data(), a.data());
			fast_->depthwiseConv3x3S16(in.data(), size, size, c, stride, pf.data(), mult.data(), b.data());
			ASSERT_EQ(a, b) << "size " << size << " c " << c << " stride " << stride;
		}
	}
}

TEST_P(KernelPathTest, AddSaturatesLikeReference)
{
	for (std::size_t n : { std::size_t { 1 }, std::size_t { 15 }, std::size_t { 100352 } }) {
		const auto x = activations(n), y = activations(n);
		std::vector<std::int16_t> s1(n), r1(n), s2(n), r2(n);
		ref_.addS16(x.data(), y.data(), n, s1.data(), r1.data());
		fast_->addS16(x.data(), y.data(), n, s2.data(), r2.data());
		ASSERT_EQ(s1, s2);
		ASSERT_EQ(r1, r2);
		// In place, as the network runs it.
		std::vector<std::int16_t> inPlace = x;
		fast_->addS16(inPlace.data(), y.data(), n, inPlace.data(), nullptr);
		ASSERT_EQ(inPlace, s1);
	}
}

TEST_P(KernelPathTest, PoolAndFullyConnectedMatchReference)
{
	const auto in = activations(49 * 256);
	std::int16_t a[256], b[256];
	ref_.globalAvgPoolS16(in.data(), 49, 256, 1.0f / 49.0f, a);
	fast_->globalAvgPoolS16(in.data(), 49, 256, 1.0f / 49.0f, b);
	ASSERT_TRUE(std::equal(a, a + 256, b));

	const auto w = weights(136 * 256);
	const auto bias = biases(136);
	const auto scales = multipliers(136);
	std::vector<std::int16_t> pr(ref_.pointwisePackedSize(136, 256)), pf(fast_->pointwisePackedSize(136, 256));
	ref_.packPointwise(w.data(), 136, 256, pr.data());
	fast_->packPointwise(w.data(), 136, 256, pf.data());
	float fa[136], fb[136];
	ref_.fullyConnectedS16(a, 256, pr.data(), bias.data(), 136, scales.data(), fa);
	fast_->fullyConnectedS16(a, 256, pf.data(), bias.data(), 136, scales.data(), fb);
	for (int i = 0; i < 136; ++i)
		ASSERT_EQ(fa[i], fb[i]) << "output " << i; // exact float equality is the point
}

TEST_P(KernelPathTest, Conv3x3ValidMatchesReference)
{
	// The detector's input sizes (after the crop to whole cells), odd and tiny ones.
	for (auto [h, w, cout] : { std::tuple { 64, 416, 16 }, { 35, 37, 16 }, { 3, 3, 16 }, { 6, 11, 8 }, { 9, 7, 32 } }) {
		const auto in = activations(static_cast<std::size_t>(h) * w * 3);
		const auto wt = weights(static_cast<std::size_t>(cout) * 27);
		const auto bias = biases(cout);
		const auto mult = multipliers(cout);
		std::vector<std::int16_t> pr(ref_.pointwisePackedSize(cout, 27)), pf(fast_->pointwisePackedSize(cout, 27));
		ref_.packPointwise(wt.data(), cout, 27, pr.data());
		fast_->packPointwise(wt.data(), cout, 27, pf.data());
		std::vector<std::int16_t> a(static_cast<std::size_t>(h - 2) * (w - 2) * cout), b(a.size(), 7);
		ref_.conv3x3ValidS16(in.data(), h, w, pr.data(), bias.data(), cout, mult.data(), a.data());
		fast_->conv3x3ValidS16(in.data(), h, w, pf.data(), bias.data(), cout, mult.data(), b.data());
		ASSERT_EQ(a, b) << h << "×" << w << " cout " << cout;
	}
}

TEST_P(KernelPathTest, MaxPoolMatchesReference)
{
	for (auto [h, w, c] :
	     { std::tuple { 414, 62, 16 }, { 207, 31, 32 }, { 13, 13, 512 }, { 8, 13, 512 }, { 1, 1, 16 }, { 5, 2, 48 } }) {
		for (int stride : { 1, 2 })
			for (bool leaky : { false, true }) {
				const auto in = activations(static_cast<std::size_t>(h) * w * c);
				const int ho = (h + stride - 1) / stride, wo = (w + stride - 1) / stride;
				std::vector<std::int16_t> a(static_cast<std::size_t>(ho) * wo * c), b(a.size(), 7);
				ref_.maxPool2x2S16(in.data(), h, w, c, stride, leaky, a.data());
				fast_->maxPool2x2S16(in.data(), h, w, c, stride, leaky, b.data());
				ASSERT_EQ(a, b) << h << "×" << w << " c " << c << " stride " << stride << " leaky " << leaky;
			}
	}
}

TEST_P(KernelPathTest, LeakyIsExactOverTheWholeInt16Range)
{
	// All 65536 values, as 16 channels of 4096 pixels: a 1×1 pool window is the identity.
	std::vector<std::int16_t> in(65536), a(in.size()), b(in.size());
	for (int i = 0; i < 65536; ++i)
		in[i] = static_cast<std::int16_t>(i - 32768);
	ref_.maxPool2x2S16(in.data(), 1, 4096, 16, 2, true, a.data());
	fast_->maxPool2x2S16(in.data(), 1, 4096, 16, 2, true, b.data());
	// Stride 2 keeps even pixels; check those against the scalar definition too.
	for (int x = 0; x < 2048; ++x)
		for (int ch = 0; ch < 16; ++ch) {
			const std::int16_t m = std::max(in[(2 * x) * 16 + ch], in[(2 * x + 1) * 16 + ch]);
			ASSERT_EQ(a[x * 16 + ch], leaky16(m));
		}
	ASSERT_EQ(std::vector<std::int16_t>(a.begin(), a.begin() + 2048 * 16), std::vector<std::int16_t>(b.begin(), b.begin() + 2048 * 16));
}

TEST_P(KernelPathTest, DetectorHeadMatchesReference)
{
	// conv8: 512 → 25 padded to 32, per cell through the fully connected op, at int16 extremes.
	const auto in = activations(169 * 512);
	const auto w = weights(32 * 512);
	const auto bias = biases(32);
	const auto scales = multipliers(32);
	std::vector<std::int16_t> pr(ref_.pointwisePackedSize(32, 512)), pf(fast_->pointwisePackedSize(32, 512));
	ref_.packPointwise(w.data(), 32, 512, pr.data());
	fast_->packPointwise(w.data(), 32, 512, pf.data());
	for (int p = 0; p < 169; ++p) {
		float fa[32], fb[32];
		ref_.fullyConnectedS16(in.data() + p * 512, 512, pr.data(), bias.data(), 32, scales.data(), fa);
		fast_->fullyConnectedS16(in.data() + p * 512, 512, pf.data(), bias.data(), 32, scales.data(), fb);
		for (int i = 0; i < 32; ++i)
			ASSERT_EQ(fa[i], fb[i]) << "cell " << p << " output " << i;
	}
}

INSTANTIATE_TEST_SUITE_P(Paths, KernelPathTest, ::testing::ValuesIn(kPaths), [](const auto &info) { return std::string(info.param.name); });

TEST(ReferenceKernels, RequantisationRoundsHalfToEvenAndClamps)
{
	EXPECT_EQ(requantize(5, 0.5f, false), 2); // 2.5 → 2
	EXPECT_EQ(requantize(7, 0.5f, false), 4); // 3.5 → 4
	EXPECT_EQ(requantize(-5, 0.5f, false), -2);
	EXPECT_EQ(requantize(-5, 0.5f, true), 0);
	EXPECT_EQ(requantize(1 << 30, 1.0f, false), 32767);
	EXPECT_EQ(requantize(-(1 << 30), 1.0f, false), -32768);
}

TEST(ReferenceKernels, DepthwiseUsesTensorFlowSamePadding)
{
	// A 4×4 image of 16 channels of ones, all weights 1: stride 2 pads only after, so output (0,0)
	// sums a full 3×3 window (9) and output (1,1) sums 2×2 (4); stride 1 corner sums 2×2.
	const KernelSet &k = referenceKernels();
	std::vector<std::int16_t> in(4 * 4 * 16, 1), packed(k.depthwisePackedSize(16));
	std::vector<std::int8_t> w(9 * 16, 1);
	k.packDepthwise(w.data(), 16, packed.data());
	std::vector<float> mult(16, 1.0f);
	std::vector<std::int16_t> out2(2 * 2 * 16), out1(4 * 4 * 16);
	k.depthwiseConv3x3S16(in.data(), 4, 4, 16, 2, packed.data(), mult.data(), out2.data());
	EXPECT_EQ(out2[0], 9);
	EXPECT_EQ(out2[3 * 16], 4);
	k.depthwiseConv3x3S16(in.data(), 4, 4, 16, 1, packed.data(), mult.data(), out1.data());
	EXPECT_EQ(out1[0], 4);
	EXPECT_EQ(out1[(1 * 4 + 1) * 16], 9);
}

TEST(ReferenceKernels, LeakyAndMaxPoolFollowTheirDefinitions)
{
	EXPECT_EQ(leaky16(100), 100);
	EXPECT_EQ(leaky16(0), 0);
	EXPECT_EQ(leaky16(-10), -1); // -10 · 3277 / 2^15 = -1.0001 → -1
	EXPECT_EQ(leaky16(-5), -1); // -0.50005 → -1
	EXPECT_EQ(leaky16(-4), 0); // -0.4 → 0
	EXPECT_EQ(leaky16(-32768), -3277);
	// "same" 2×2 pooling of a 3×3 single-value-per-pixel image (16 channels alike): stride 2 gives
	// 2×2, the last row/column pooling one row/column; stride 1 keeps 3×3.
	const KernelSet &k = referenceKernels();
	std::vector<std::int16_t> in(9 * 16);
	for (int p = 0; p < 9; ++p)
		for (int ch = 0; ch < 16; ++ch)
			in[p * 16 + ch] = static_cast<std::int16_t>(p == 4 ? -100 : p);
	std::vector<std::int16_t> out2(4 * 16), out1(9 * 16);
	k.maxPool2x2S16(in.data(), 3, 3, 16, 2, false, out2.data());
	EXPECT_EQ(out2[0], 3); // max(0, 1, 3, -100)
	EXPECT_EQ(out2[1 * 16], 5); // max(2, 5)
	EXPECT_EQ(out2[2 * 16], 7); // max(6, 7)
	EXPECT_EQ(out2[3 * 16], 8);
	k.maxPool2x2S16(in.data(), 3, 3, 16, 1, true, out1.data());
	EXPECT_EQ(out1[8 * 16], 8);
	EXPECT_EQ(out1[4 * 16], 8); // max(-100, 5, 7, 8)
}

TEST(KernelSelection, BestIsTheFastestAvailable)
{
	const KernelSet &best = bestKernels();
	if (neonKernels())
		EXPECT_STREQ(best.name, "neon");
	else if (avx2Kernels())
		EXPECT_STREQ(best.name, "avx2");
	else
		EXPECT_STREQ(best.name, "reference");
}

} // namespace
} // namespace moodcam::nn
