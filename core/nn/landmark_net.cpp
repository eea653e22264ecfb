// Float and integer forms of the landmark network; both follow face-api's denseBlock4 exactly.
#include "core/nn/landmark_net.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam::nn {

namespace {

constexpr int kConvsPerBlock = 4;

std::string faceApiName(int block, int conv, const char *what)
{
	return "dense" + std::to_string(block) + "/conv" + std::to_string(conv) + "/" + what;
}

float maxAbs(const std::vector<float> &v, std::size_t n)
{
	float m = 0.0f;
	for (std::size_t i = 0; i < n; ++i)
		m = std::max(m, std::fabs(v[i]));
	return m;
}

// TF "same" padding before the first row/column (see kernels.hpp).
int padBefore(int stride) { return stride == 1 ? 1 : 0; }

// Depthwise 3×3: in [s][s][c], filter [3][3][c] → out [so][so][c].
void depthwiseF32(const float *in, int s, int c, int stride, const float *f, float *out)
{
	const int so = stride == 1 ? s : s / 2, pad = padBefore(stride);
	for (int y = 0; y < so; ++y)
		for (int x = 0; x < so; ++x) {
			float *o = out + (static_cast<std::size_t>(y) * so + x) * c;
			std::fill(o, o + c, 0.0f);
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx) {
					const int iy = y * stride - pad + ky, ix = x * stride - pad + kx;
					if (iy < 0 || iy >= s || ix < 0 || ix >= s)
						continue;
					const float *i = in + (static_cast<std::size_t>(iy) * s + ix) * c;
					const float *w = f + (ky * 3 + kx) * c;
					for (int ch = 0; ch < c; ++ch)
						o[ch] += i[ch] * w[ch];
				}
		}
}

// Pointwise: in [pixels][cin], w [cin][cout] → out [pixels][cout] + bias.
void pointwiseF32(const float *in, int pixels, int cin, const float *w, const float *bias, int cout, float *out)
{
	for (int p = 0; p < pixels; ++p) {
		float *o = out + static_cast<std::size_t>(p) * cout;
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

// 3×3 stride 2 conv on 3 channels: filter HWIO [3][3][3][cout].
void conv3x3S2F32(const float *in, int s, const float *f, const float *bias, int cout, float *out)
{
	const int so = s / 2;
	for (int y = 0; y < so; ++y)
		for (int x = 0; x < so; ++x) {
			float *o = out + (static_cast<std::size_t>(y) * so + x) * cout;
			std::copy(bias, bias + cout, o);
			for (int ky = 0; ky < 3; ++ky)
				for (int kx = 0; kx < 3; ++kx) {
					const int iy = 2 * y + ky, ix = 2 * x + kx;
					if (iy >= s || ix >= s)
						continue;
					for (int ci = 0; ci < 3; ++ci) {
						const float a = in[(iy * s + ix) * 3 + ci];
						const float *w = f + ((ky * 3 + kx) * 3 + ci) * cout;
						for (int n = 0; n < cout; ++n)
							o[n] += a * w[n];
					}
				}
		}
}

void reluF32(float *v, std::size_t n)
{
	for (std::size_t i = 0; i < n; ++i)
		v[i] = std::max(v[i], 0.0f);
}

} // namespace

void ActivationRanges::merge(const ActivationRanges &o)
{
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		block[b] = std::max(block[b], o.block[b]);
		for (int l = 0; l < kConvsPerBlock; ++l)
			depthwise[b][l] = std::max(depthwise[b][l], o.depthwise[b][l]);
	}
}

std::string quantName(int block, int conv, const char *what)
{
	return "q/b" + std::to_string(block) + "c" + std::to_string(conv) + "/" + what;
}

Result<LandmarkNetF32> LandmarkNetF32::load(const ModelFile &m)
{
	LandmarkNetF32 net;
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		const DenseBlockSpec &spec = kDenseBlocks[b];
		for (int l = 0; l < kConvsPerBlock; ++l) {
			Conv &c = net.convs_[b][l];
			const int cin = l == 0 ? spec.cin : spec.cout;
			if (b == 0 && l == 0) {
				auto f = readFloats(m, faceApiName(b, l, "filters"), { 3, 3, 3, spec.cout });
				if (!f)
					return f.status();
				c.weights = std::move(*f);
			} else {
				auto d = readFloats(m, faceApiName(b, l, "depthwise_filter"), { 3, 3, cin, 1 });
				if (!d)
					return d.status();
				auto p = readFloats(m, faceApiName(b, l, "pointwise_filter"), { 1, 1, cin, spec.cout });
				if (!p)
					return p.status();
				c.depthwise = std::move(*d);
				c.weights = std::move(*p);
			}
			auto bias = readFloats(m, faceApiName(b, l, "bias"), { spec.cout });
			if (!bias)
				return bias.status();
			c.bias = std::move(*bias);
		}
	}
	auto fw = readFloats(m, "fc/weights", { 256, kLandmarkOutputs });
	if (!fw)
		return fw.status();
	auto fb = readFloats(m, "fc/bias", { kLandmarkOutputs });
	if (!fb)
		return fb.status();
	net.fcWeights_ = std::move(*fw);
	net.fcBias_ = std::move(*fb);
	return net;
}

void LandmarkNetF32::run(const float *input, float *out, ActivationRanges *ranges)
{
	constexpr std::size_t kMax = 56 * 56 * 32;
	for (auto &b : buf_)
		b.resize(kMax);
	std::vector<float> &x = buf_[0], &t = buf_[1], &dw = buf_[2], &o = buf_[3], &r = buf_[4];
	std::copy(input, input + kLandmarkInputValues, x.begin());
	ActivationRanges seen;
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		const DenseBlockSpec &spec = kDenseBlocks[b];
		const int so = spec.inSize / 2, pixels = so * so;
		const std::size_t n = static_cast<std::size_t>(pixels) * spec.cout;
		float &blockMax = seen.block[b];
		for (int l = 0; l < kConvsPerBlock; ++l) {
			const Conv &c = convs_[b][l];
			const float *src = l == 0 ? x.data() : r.data();
			float *dst = l == 0 ? t.data() : o.data();
			if (b == 0 && l == 0) {
				conv3x3S2F32(src, spec.inSize, c.weights.data(), c.bias.data(), spec.cout, dst);
			} else {
				const int cin = l == 0 ? spec.cin : spec.cout;
				const int s = l == 0 ? spec.inSize : so;
				depthwiseF32(src, s, cin, l == 0 ? 2 : 1, c.depthwise.data(), dw.data());
				seen.depthwise[b][l] = maxAbs(dw, static_cast<std::size_t>(pixels) * cin);
				pointwiseF32(dw.data(), pixels, cin, c.weights.data(), c.bias.data(), spec.cout, dst);
			}
			if (l == 0) {
				reluF32(t.data(), n); // o1 = relu(conv0)
				blockMax = std::max(blockMax, maxAbs(t, n));
			} else {
				blockMax = std::max(blockMax, maxAbs(o, n));
				for (std::size_t i = 0; i < n; ++i)
					t[i] += o[i];
				blockMax = std::max(blockMax, maxAbs(t, n));
			}
			std::copy(t.begin(), t.begin() + n, r.begin());
			reluF32(r.data(), n);
		}
		std::copy(r.begin(), r.begin() + n, x.begin());
	}
	// Global average pool over 7×7, then fc.
	float pooled[256] = {};
	for (int p = 0; p < 49; ++p)
		for (int ch = 0; ch < 256; ++ch)
			pooled[ch] += x[p * 256 + ch];
	for (float &v : pooled)
		v /= 49.0f;
	for (int k = 0; k < kLandmarkOutputs; ++k)
		out[k] = fcBias_[k];
	for (int ch = 0; ch < 256; ++ch)
		for (int k = 0; k < kLandmarkOutputs; ++k)
			out[k] += pooled[ch] * fcWeights_[ch * kLandmarkOutputs + k];
	if (ranges)
		ranges->merge(seen);
}

namespace {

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
		if (b > (1 << 30) || b < -(1 << 30))
			return invalidArgument("model '" + m.source() + "': tensor '" + name + "' holds a bias beyond ±2^30");
	return std::vector<std::int32_t>(v.begin(), v.end());
}

Status checkMultipliers(const ModelFile &m, const std::string &what, const std::vector<float> &mult)
{
	for (float x : mult)
		if (!std::isfinite(x) || x <= 0.0f || x > 65536.0f)
			return invalidArgument("model '" + m.source() + "': requantisation of '" + what + "' is out of range");
	return {};
}

} // namespace

Result<std::unique_ptr<LandmarkNetS8>> LandmarkNetS8::load(const ModelFile &m, const KernelSet &k)
{
	auto net = std::make_unique<LandmarkNetS8>();
	net->kernels_ = &k;
	auto inScale = scale(m, "q/input_scale");
	if (!inScale)
		return inScale.status();
	net->inputScale_ = *inScale;
	float prevScale = *inScale;
	float blockScale = 0.0f;
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		const DenseBlockSpec &spec = kDenseBlocks[b];
		auto bs = scale(m, "q/b" + std::to_string(b) + "/scale");
		if (!bs)
			return bs.status();
		blockScale = *bs;
		for (int l = 0; l < kConvsPerBlock; ++l) {
			Conv &c = net->convs_[b][l];
			const int cin = l == 0 ? spec.cin : spec.cout;
			const float inScaleL = l == 0 ? prevScale : blockScale;
			float pwInScale = inScaleL;
			std::vector<std::int8_t> w;
			if (b == 0 && l == 0) {
				auto wq = readWeightsS8(m, quantName(b, l, "weights"), { spec.cout, 27 });
				if (!wq)
					return wq.status();
				w = std::move(*wq);
			} else {
				auto dq = readWeightsS8(m, quantName(b, l, "dw_weights"), { 9, cin });
				if (!dq)
					return dq.status();
				auto ds = readScales(m, quantName(b, l, "dw_scales"), cin);
				if (!ds)
					return ds.status();
				auto da = scale(m, quantName(b, l, "dw_act_scale"));
				if (!da)
					return da.status();
				c.depthwise.resize(k.depthwisePackedSize(cin));
				k.packDepthwise(dq->data(), cin, c.depthwise.data());
				for (float s : *ds)
					c.depthwiseMult.push_back(inScaleL * s / *da);
				MOODCAM_TRY(checkMultipliers(m, quantName(b, l, "dw_weights"), c.depthwiseMult));
				pwInScale = *da;
				auto wq = readWeightsS8(m, quantName(b, l, "pw_weights"), { spec.cout, cin });
				if (!wq)
					return wq.status();
				w = std::move(*wq);
			}
			const int k27 = (b == 0 && l == 0) ? 27 : cin;
			auto ws = readScales(m, quantName(b, l, (b == 0 && l == 0) ? "scales" : "pw_scales"), spec.cout);
			if (!ws)
				return ws.status();
			auto bias = biasS32(m, quantName(b, l, "bias"), spec.cout);
			if (!bias)
				return bias.status();
			c.weights.resize(k.pointwisePackedSize(spec.cout, k27));
			k.packPointwise(w.data(), spec.cout, k27, c.weights.data());
			c.bias = std::move(*bias);
			for (float s : *ws)
				c.mult.push_back(pwInScale * s / blockScale);
			MOODCAM_TRY(checkMultipliers(m, quantName(b, l, "pw_weights"), c.mult));
		}
		prevScale = blockScale;
	}
	auto fw = readWeightsS8(m, "q/fc/weights", { kLandmarkOutputs, 256 });
	if (!fw)
		return fw.status();
	auto fs = readScales(m, "q/fc/scales", kLandmarkOutputs);
	if (!fs)
		return fs.status();
	auto fb = biasS32(m, "q/fc/bias", kLandmarkOutputs);
	if (!fb)
		return fb.status();
	net->fcWeights_.resize(k.pointwisePackedSize(kLandmarkOutputs, 256));
	k.packPointwise(fw->data(), kLandmarkOutputs, 256, net->fcWeights_.data());
	net->fcBias_ = std::move(*fb);
	for (float s : *fs)
		net->fcScales_.push_back(blockScale * s);
	net->poolMult_ = 1.0f / 49.0f;

	// Arena: the input and four slots of the largest activation (56×56×32), 32-byte aligned.
	constexpr std::size_t kSlot = 56 * 56 * 32, kInput = (kLandmarkInputValues + 15) / 16 * 16;
	net->arena_.assign(kInput + 4 * kSlot + 16, 0);
	std::int16_t *base = net->arena_.data();
	while (reinterpret_cast<std::uintptr_t>(base) % 32 != 0)
		++base;
	net->input_ = base;
	for (int i = 0; i < 4; ++i)
		net->slot_[i] = base + kInput + i * kSlot;
	return net;
}

void LandmarkNetS8::setInput(const float *normalised) noexcept
{
	const float inv = 1.0f / inputScale_;
	for (int i = 0; i < kLandmarkInputValues; ++i)
		input_[i] = saturate16(static_cast<std::int32_t>(std::nearbyint(normalised[i] * inv)));
}

void LandmarkNetS8::run(float *out) noexcept
{
	const KernelSet &k = *kernels_;
	std::int16_t *sum = slot_[0], *dw = slot_[1], *conv = slot_[2], *act = slot_[3];
	const std::int16_t *x = input_;
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		const DenseBlockSpec &spec = kDenseBlocks[b];
		const int so = spec.inSize / 2, pixels = so * so;
		const std::size_t n = static_cast<std::size_t>(pixels) * spec.cout;
		for (int l = 0; l < kConvsPerBlock; ++l) {
			const Conv &c = convs_[b][l];
			const int cin = l == 0 ? spec.cin : spec.cout;
			// conv 1 reads o1 (already ReLU'd, held in sum); convs 2 and 3 read relu(sum) in act.
			const std::int16_t *src = l == 0 ? x : (l == 1 ? sum : act);
			std::int16_t *dst = l == 0 ? sum : conv;
			if (b == 0 && l == 0) {
				k.conv3x3S2S16(src, spec.inSize, spec.inSize, c.weights.data(), c.bias.data(), spec.cout, c.mult.data(),
					       true, dst);
			} else {
				const int s = l == 0 ? spec.inSize : so;
				k.depthwiseConv3x3S16(src, s, s, cin, l == 0 ? 2 : 1, c.depthwise.data(), c.depthwiseMult.data(), dw);
				k.pointwiseConvS16(dw, pixels, cin, c.weights.data(), c.bias.data(), spec.cout, c.mult.data(), l == 0, dst);
			}
			if (l > 0)
				k.addS16(sum, conv, n, sum, act);
		}
		x = act;
	}
	std::int16_t pooled[256];
	k.globalAvgPoolS16(x, 49, 256, poolMult_, pooled);
	k.fullyConnectedS16(pooled, 256, fcWeights_.data(), fcBias_.data(), kLandmarkOutputs, fcScales_.data(), out);
}

} // namespace moodcam::nn
