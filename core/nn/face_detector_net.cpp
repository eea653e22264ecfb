// Float and integer forms of face-api's TinyFaceDetector; both follow its runMobilenet exactly.
#include "core/nn/face_detector_net.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam::nn {

namespace {

constexpr float kLeakySlope = 0.1f;
constexpr int kHeadIn = kDetectorChannels[kDetectorConvs];

std::string convName(int conv, const char *what) { return "conv" + std::to_string(conv) + "/" + what; }

float maxAbs(const float *v, std::size_t n)
{
	float m = 0.0f;
	for (std::size_t i = 0; i < n; ++i)
		m = std::max(m, std::fabs(v[i]));
	return m;
}

// 3×3 "valid" conv on 3 channels: filter HWIO [3][3][3][cout] → out [h-2][w-2][cout] + bias.
void conv3x3ValidF32(const float *in, int h, int w, const float *f, const float *bias, int cout, float *out)
{
	for (int y = 0; y < h - 2; ++y)
		for (int x = 0; x < w - 2; ++x) {
			float *o = out + (static_cast<std::size_t>(y) * (w - 2) + x) * cout;
			std::copy(bias, bias + cout, o);
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx)
					for (int ci = 0; ci < 3; ++ci) {
						const float a = in[((static_cast<std::size_t>(y) + ky) * w + x + kx) * 3 + ci];
						const float *wr = f + ((ky * 3 + kx) * 3 + ci) * cout;
						for (int n = 0; n < cout; ++n)
							o[n] += a * wr[n];
					}
		}
}

// Depthwise 3×3, pad 1 on every side (face-api pads, then convolves "valid").
void depthwiseF32(const float *in, int h, int w, int c, const float *f, float *out)
{
	for (int y = 0; y < h; ++y)
		for (int x = 0; x < w; ++x) {
			float *o = out + (static_cast<std::size_t>(y) * w + x) * c;
			std::fill(o, o + c, 0.0f);
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx) {
					const int iy = y - 1 + ky, ix = x - 1 + kx;
					if (iy < 0 || iy >= h || ix < 0 || ix >= w)
						continue;
					const float *i = in + (static_cast<std::size_t>(iy) * w + ix) * c;
					const float *wt = f + (ky * 3 + kx) * c;
					for (int ch = 0; ch < c; ++ch)
						o[ch] += i[ch] * wt[ch];
				}
		}
}

// Pointwise: in [pixels][cin], w [cin][cout] → out [pixels][outStride] + bias.
void pointwiseF32(const float *in, int pixels, int cin, const float *w, const float *bias, int cout, int outStride, float *out)
{
	for (int p = 0; p < pixels; ++p) {
		float *o = out + static_cast<std::size_t>(p) * outStride;
		std::copy(bias, bias + cout, o);
		const float *i = in + static_cast<std::size_t>(p) * cin;
		for (int k = 0; k < cin; ++k) {
			const float a = i[k];
			const float *wr = w + static_cast<std::size_t>(k) * cout;
			for (int n = 0; n < cout; ++n)
				o[n] += a * wr[n];
		}
	}
}

// leaky then max pool 2×2, TF "same" (padding after only; padded cells never win).
void leakyPoolF32(const float *in, int h, int w, int c, int stride, float *out)
{
	const int ho = (h + stride - 1) / stride, wo = (w + stride - 1) / stride;
	for (int y = 0; y < ho; ++y)
		for (int x = 0; x < wo; ++x) {
			float *o = out + (static_cast<std::size_t>(y) * wo + x) * c;
			std::fill(o, o + c, -INFINITY);
			for (int dy = 0; dy < 2; ++dy)
				for (int dx = 0; dx < 2; ++dx) {
					const int iy = y * stride + dy, ix = x * stride + dx;
					if (iy >= h || ix >= w)
						continue;
					const float *i = in + (static_cast<std::size_t>(iy) * w + ix) * c;
					for (int ch = 0; ch < c; ++ch) {
						const float v = i[ch] < 0.0f ? kLeakySlope * i[ch] : i[ch];
						o[ch] = std::max(o[ch], v);
					}
				}
		}
}

Result<float> scale(const ModelFile &m, const std::string &name)
{
	auto t = m.expect(name, DType::F32, { 1 });
	if (!t)
		return t.status();
	const float s = (*t)->as<float>()[0];
	if (!std::isfinite(s) || s <= 0.0f)
		return invalidArgument("model '" + m.source() + "': scale '" + name + "' must be a positive finite number");
	return s;
}

Result<std::vector<std::int32_t>> biasS32(const ModelFile &m, const std::string &name, int n)
{
	auto t = m.expect(name, DType::S32, { n });
	if (!t)
		return t.status();
	auto v = (*t)->as<std::int32_t>();
	for (std::int32_t b : v)
		if (b > (1 << 24) || b < -(1 << 24))
			return invalidArgument("model '" + m.source() + "': tensor '" + name + "' holds a bias beyond ±2^24");
	return std::vector<std::int32_t>(v.begin(), v.end());
}

Status checkMultipliers(const ModelFile &m, const std::string &what, const std::vector<float> &mult)
{
	for (float x : mult)
		if (!std::isfinite(x) || x <= 0.0f || x > 65536.0f)
			return invalidArgument("model '" + m.source() + "': requantisation of '" + what + "' is out of range");
	return {};
}

std::size_t alignUp(std::size_t n) { return (n + 31) / 32 * 32; }

} // namespace

DetectorShape DetectorShape::of(int inputH, int inputW) noexcept
{
	DetectorShape s;
	s.h[0] = inputH - 2;
	s.w[0] = inputW - 2;
	for (int i = 1; i <= kDetectorConvs; ++i) {
		const int stride = i < kDetectorConvs ? 2 : 1;
		s.h[i] = (s.h[i - 1] + stride - 1) / stride;
		s.w[i] = (s.w[i - 1] + stride - 1) / stride;
	}
	return s;
}

bool validDetectorInput(int inputH, int inputW) noexcept
{
	auto ok = [](int n) { return n >= 64 && n <= 1024 && n % kDetectorCellPixels == 0; };
	return ok(inputH) && ok(inputW);
}

void DetectorRanges::merge(const DetectorRanges &o)
{
	for (int i = 0; i < kDetectorConvs; ++i) {
		conv[i] = std::max(conv[i], o.conv[i]);
		depthwise[i] = std::max(depthwise[i], o.depthwise[i]);
	}
}

std::string detectorQuantName(int conv, const char *what) { return "q/conv" + std::to_string(conv) + "/" + what; }

Result<DetectorAnchors> readDetectorAnchors(const ModelFile &m)
{
	if (!m.find("tiny_face/anchors"))
		return invalidArgument("model '" + m.source() + "' is not a face detector model (it has no 'tiny_face/anchors' tensor)");
	auto a = readFloats(m, "tiny_face/anchors", { kDetectorAnchors, 2 });
	if (!a)
		return a.status();
	DetectorAnchors anchors;
	for (int i = 0; i < kDetectorAnchors; ++i)
		for (int k = 0; k < 2; ++k) {
			const float v = (*a)[i * 2 + k];
			if (!(v > 0.0f && v < 64.0f))
				return invalidArgument("model '" + m.source() + "': anchor " + std::to_string(i) + " is out of range");
			anchors[i][k] = v;
		}
	return anchors;
}

Result<FaceDetectorNetF32> FaceDetectorNetF32::load(const ModelFile &m)
{
	auto anchors = readDetectorAnchors(m);
	if (!anchors)
		return anchors.status();
	FaceDetectorNetF32 net;
	for (int i = 0; i < kDetectorConvs; ++i) {
		Conv &c = net.convs_[i];
		const int cin = kDetectorChannels[i], cout = kDetectorChannels[i + 1];
		if (i == 0) {
			auto f = readFloats(m, convName(i, "filters"), { 3, 3, 3, cout });
			if (!f)
				return f.status();
			c.weights = std::move(*f);
		} else {
			auto d = readFloats(m, convName(i, "depthwise_filter"), { 3, 3, cin, 1 });
			if (!d)
				return d.status();
			auto p = readFloats(m, convName(i, "pointwise_filter"), { 1, 1, cin, cout });
			if (!p)
				return p.status();
			c.depthwise = std::move(*d);
			c.weights = std::move(*p);
		}
		auto bias = readFloats(m, convName(i, "bias"), { cout });
		if (!bias)
			return bias.status();
		c.bias = std::move(*bias);
	}
	auto hw = readFloats(m, "conv8/filters", { 1, 1, kHeadIn, kDetectorOutputs });
	if (!hw)
		return hw.status();
	auto hb = readFloats(m, "conv8/bias", { kDetectorOutputs });
	if (!hb)
		return hb.status();
	net.headWeights_ = std::move(*hw);
	net.headBias_ = std::move(*hb);
	return net;
}

void FaceDetectorNetF32::run(const float *input, int h, int w, float *out, DetectorRanges *ranges)
{
	const DetectorShape s = DetectorShape::of(h, w);
	const std::size_t big = static_cast<std::size_t>(h) * w * 16;
	a_.resize(big);
	b_.resize(big);
	c_.resize(big);
	DetectorRanges seen;
	conv3x3ValidF32(input, h, w, convs_[0].weights.data(), convs_[0].bias.data(), 16, a_.data());
	seen.conv[0] = maxAbs(a_.data(), static_cast<std::size_t>(s.h[0]) * s.w[0] * 16);
	leakyPoolF32(a_.data(), s.h[0], s.w[0], 16, 2, b_.data());
	for (int i = 1; i < kDetectorConvs; ++i) {
		const int cin = kDetectorChannels[i], cout = kDetectorChannels[i + 1];
		const int pixels = s.h[i] * s.w[i];
		depthwiseF32(b_.data(), s.h[i], s.w[i], cin, convs_[i].depthwise.data(), c_.data());
		seen.depthwise[i] = maxAbs(c_.data(), static_cast<std::size_t>(pixels) * cin);
		pointwiseF32(c_.data(), pixels, cin, convs_[i].weights.data(), convs_[i].bias.data(), cout, cout, a_.data());
		seen.conv[i] = maxAbs(a_.data(), static_cast<std::size_t>(pixels) * cout);
		leakyPoolF32(a_.data(), s.h[i], s.w[i], cout, i < kDetectorConvs - 1 ? 2 : 1, b_.data());
	}
	const int cells = s.cellsH() * s.cellsW();
	for (int p = 0; p < cells; ++p)
		std::fill(out + p * kDetectorOutputStride + kDetectorOutputs, out + (p + 1) * kDetectorOutputStride, 0.0f);
	pointwiseF32(b_.data(), cells, kHeadIn, headWeights_.data(), headBias_.data(), kDetectorOutputs, kDetectorOutputStride, out);
	if (ranges)
		ranges->merge(seen);
}

Result<std::unique_ptr<FaceDetectorNetS8>> FaceDetectorNetS8::load(const ModelFile &m, const KernelSet &k, int maxH, int maxW)
{
	if (!validDetectorInput(maxH, maxW))
		return invalidArgument("face detector input " + std::to_string(maxW) + "×" + std::to_string(maxH) +
				       " is not a multiple of 32 in 64..1024");
	auto anchors = readDetectorAnchors(m);
	if (!anchors)
		return anchors.status();
	auto net = std::make_unique<FaceDetectorNetS8>();
	net->kernels_ = &k;
	net->maxH_ = maxH;
	net->maxW_ = maxW;
	auto inScale = scale(m, "q/input_scale");
	if (!inScale)
		return inScale.status();
	net->inputScale_ = *inScale;
	float prevScale = *inScale;
	for (int i = 0; i < kDetectorConvs; ++i) {
		Conv &c = net->convs_[i];
		const int cin = kDetectorChannels[i], cout = kDetectorChannels[i + 1];
		auto outScale = scale(m, detectorQuantName(i, "act_scale"));
		if (!outScale)
			return outScale.status();
		float pwInScale = prevScale;
		const int k27 = i == 0 ? 27 : cin;
		if (i > 0) {
			auto dq = readWeightsS8(m, detectorQuantName(i, "dw_weights"), { 9, cin });
			if (!dq)
				return dq.status();
			auto ds = readScales(m, detectorQuantName(i, "dw_scales"), cin);
			if (!ds)
				return ds.status();
			auto da = scale(m, detectorQuantName(i, "dw_act_scale"));
			if (!da)
				return da.status();
			c.depthwise.resize(k.depthwisePackedSize(cin));
			k.packDepthwise(dq->data(), cin, c.depthwise.data());
			for (float s : *ds)
				c.depthwiseMult.push_back(prevScale * s / *da);
			MOODCAM_TRY(checkMultipliers(m, detectorQuantName(i, "dw_weights"), c.depthwiseMult));
			pwInScale = *da;
		}
		auto wq = readWeightsS8(m, detectorQuantName(i, "weights"), { cout, k27 });
		if (!wq)
			return wq.status();
		auto ws = readScales(m, detectorQuantName(i, "scales"), cout);
		if (!ws)
			return ws.status();
		auto bias = biasS32(m, detectorQuantName(i, "bias"), cout);
		if (!bias)
			return bias.status();
		c.weights.resize(k.pointwisePackedSize(cout, k27));
		k.packPointwise(wq->data(), cout, k27, c.weights.data());
		c.bias = std::move(*bias);
		for (float s : *ws)
			c.mult.push_back(pwInScale * s / *outScale);
		MOODCAM_TRY(checkMultipliers(m, detectorQuantName(i, "weights"), c.mult));
		prevScale = *outScale;
	}
	auto hw = readWeightsS8(m, "q/conv8/weights", { kDetectorOutputStride, kHeadIn });
	if (!hw)
		return hw.status();
	auto hs = readScales(m, "q/conv8/scales", kDetectorOutputStride);
	if (!hs)
		return hs.status();
	auto hb = biasS32(m, "q/conv8/bias", kDetectorOutputStride);
	if (!hb)
		return hb.status();
	net->headWeights_.resize(k.pointwisePackedSize(kDetectorOutputStride, kHeadIn));
	k.packPointwise(hw->data(), kDetectorOutputStride, kHeadIn, net->headWeights_.data());
	net->headBias_ = std::move(*hb);
	for (float s : *hs)
		net->headScales_.push_back(prevScale * s);

	// Arena, 32-byte aligned slots: input, conv output (conv0's, [h-2][w-2][16], is the largest),
	// pooled and depthwise outputs (at most [h/2][w/2][16] and the same, for every layer).
	const DetectorShape s = DetectorShape::of(maxH, maxW);
	std::size_t convMax = 0, poolMax = 0;
	for (int i = 0; i < kDetectorConvs; ++i) {
		const std::size_t pixels = static_cast<std::size_t>(s.h[i]) * s.w[i];
		convMax = std::max(convMax, pixels * kDetectorChannels[i + 1]);
		poolMax = std::max(poolMax, static_cast<std::size_t>(s.h[i + 1]) * s.w[i + 1] * kDetectorChannels[i + 1]);
	}
	const std::size_t inputSize = alignUp(static_cast<std::size_t>(maxH) * maxW * 3);
	convMax = alignUp(convMax);
	poolMax = alignUp(poolMax);
	net->arena_.assign(inputSize + convMax + 2 * poolMax + 16, 0);
	std::int16_t *base = net->arena_.data();
	while (reinterpret_cast<std::uintptr_t>(base) % 32 != 0)
		++base;
	net->input_ = base;
	net->conv_ = base + inputSize;
	net->pooled_ = net->conv_ + convMax;
	net->dw_ = net->pooled_ + poolMax;
	return net;
}

void FaceDetectorNetS8::run(int h, int w, float *out) noexcept
{
	const KernelSet &k = *kernels_;
	const DetectorShape s = DetectorShape::of(h, w);
	k.conv3x3ValidS16(input_, h, w, convs_[0].weights.data(), convs_[0].bias.data(), 16, convs_[0].mult.data(), conv_);
	k.maxPool2x2S16(conv_, s.h[0], s.w[0], 16, 2, true, pooled_);
	for (int i = 1; i < kDetectorConvs; ++i) {
		const Conv &c = convs_[i];
		const int cin = kDetectorChannels[i], cout = kDetectorChannels[i + 1];
		k.depthwiseConv3x3S16(pooled_, s.h[i], s.w[i], cin, 1, c.depthwise.data(), c.depthwiseMult.data(), dw_);
		k.pointwiseConvS16(dw_, s.h[i] * s.w[i], cin, c.weights.data(), c.bias.data(), cout, c.mult.data(), false, conv_);
		k.maxPool2x2S16(conv_, s.h[i], s.w[i], cout, i < kDetectorConvs - 1 ? 2 : 1, true, pooled_);
	}
	const int cells = s.cellsH() * s.cellsW();
	for (int p = 0; p < cells; ++p)
		k.fullyConnectedS16(pooled_ + static_cast<std::size_t>(p) * kHeadIn, kHeadIn, headWeights_.data(), headBias_.data(),
				    kDetectorOutputStride, headScales_.data(), out + static_cast<std::size_t>(p) * kDetectorOutputStride);
}

} // namespace moodcam::nn
