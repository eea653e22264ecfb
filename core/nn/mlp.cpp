// Float and int8 forms of the small fully connected networks (terms in mlp.hpp and kernels.hpp).
#include "core/nn/mlp.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace moodcam::nn {

namespace {

constexpr int kChannelBlock = 8;
constexpr float kSigmoidRange = 8.0f;
constexpr int kSigmoidSteps = 2048; // over [−8, 8]: step 1/128

int padded(int n) { return (n + kChannelBlock - 1) / kChannelBlock * kChannelBlock; }

std::string layerName(std::string_view prefix, std::size_t l, const char *what)
{
	return std::string(prefix) + ".l" + std::to_string(l) + "." + what;
}

struct SigmoidTable {
	std::array<float, kSigmoidSteps + 1> value {};
	SigmoidTable()
	{
		for (int i = 0; i <= kSigmoidSteps; ++i) {
			const double x = -kSigmoidRange + 2.0 * kSigmoidRange * i / kSigmoidSteps;
			value[i] = static_cast<float>(1.0 / (1.0 + std::exp(-x)));
		}
	}
};

const SigmoidTable &sigmoidTable()
{
	static const SigmoidTable table;
	return table;
}

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

} // namespace

float sigmoidFromTable(float x) noexcept
{
	const auto &t = sigmoidTable().value;
	if (!(x > -kSigmoidRange)) // also NaN → 0
		return t.front();
	if (x >= kSigmoidRange)
		return t.back();
	const float pos = (x + kSigmoidRange) * (kSigmoidSteps / (2.0f * kSigmoidRange));
	const int i = std::min(static_cast<int>(pos), kSigmoidSteps - 1);
	const float f = pos - static_cast<float>(i);
	return t[i] + f * (t[i + 1] - t[i]);
}

float skipLogit(float x) noexcept
{
	const float c = std::clamp(x, kSkipFloor, 1.0f - kSkipFloor);
	return std::log(c / (1.0f - c));
}

Result<MlpF32> MlpF32::create(std::vector<MlpLayerF32> layers, const std::string &what, bool logitSkip)
{
	if (layers.empty() || layers.size() > static_cast<std::size_t>(kMaxMlpLayers))
		return invalidArgument(what + ": " + std::to_string(layers.size()) + " layers, expected 1.." +
				       std::to_string(kMaxMlpLayers));
	for (std::size_t l = 0; l < layers.size(); ++l) {
		const MlpLayerF32 &layer = layers[l];
		const std::string name = what + " layer " + std::to_string(l);
		if (layer.inputs <= 0 || layer.outputs <= 0 || padded(layer.inputs) > kMaxMlpWidth || padded(layer.outputs) > kMaxMlpWidth)
			return invalidArgument(name + ": size " + std::to_string(layer.inputs) + "→" + std::to_string(layer.outputs) +
					       " is outside 1.." + std::to_string(kMaxMlpWidth));
		if (l > 0 && layer.inputs != layers[l - 1].outputs)
			return invalidArgument(name + ": takes " + std::to_string(layer.inputs) + " inputs but the layer before gives " +
					       std::to_string(layers[l - 1].outputs));
		if (layer.weight.size() != static_cast<std::size_t>(layer.inputs) * layer.outputs ||
		    layer.bias.size() != static_cast<std::size_t>(layer.outputs))
			return invalidArgument(name + ": weight or bias has the wrong number of values");
		const auto finite = [](float v) { return std::isfinite(v); };
		if (!std::all_of(layer.weight.begin(), layer.weight.end(), finite) ||
		    !std::all_of(layer.bias.begin(), layer.bias.end(), finite))
			return invalidArgument(name + ": holds a non-finite value");
	}
	if (logitSkip && layers.front().inputs != layers.back().outputs)
		return invalidArgument(what + ": a logit skip needs as many outputs as inputs, not " +
				       std::to_string(layers.front().inputs) + " → " + std::to_string(layers.back().outputs));
	MlpF32 net;
	net.layers_ = std::move(layers);
	net.logitSkip_ = logitSkip;
	return net;
}

void MlpF32::run(const float *in, float *out, float *maxAbs) const noexcept
{
	std::array<float, kMaxMlpWidth> a {}, b {};
	std::copy(in, in + inputs(), a.begin());
	for (std::size_t l = 0; l < layers_.size(); ++l) {
		const MlpLayerF32 &layer = layers_[l];
		Eigen::Map<const Eigen::VectorXf> x(a.data(), layer.inputs);
		if (maxAbs)
			maxAbs[l] = std::max(maxAbs[l], x.cwiseAbs().maxCoeff());
		Eigen::Map<Eigen::VectorXf> y(b.data(), layer.outputs);
		y.noalias() = Eigen::Map<const RowMajor>(layer.weight.data(), layer.outputs, layer.inputs) * x;
		y += Eigen::Map<const Eigen::VectorXf>(layer.bias.data(), layer.outputs);
		if (l + 1 < layers_.size()) {
			y = y.cwiseMax(0.0f);
		} else {
			if (logitSkip_)
				for (int c = 0; c < layer.outputs; ++c)
					y(c) += skipLogit(in[c]);
			y = (1.0f + (-y.array()).exp()).inverse();
		}
		std::swap(a, b);
	}
	std::copy(a.begin(), a.begin() + outputs(), out);
}

Status addQuantizedMlp(ModelFile &file, const std::string &prefix, const MlpF32 &net, const std::vector<float> &inputRanges)
{
	const auto &layers = net.layers();
	if (inputRanges.size() != layers.size())
		return invalidArgument(prefix + ": " + std::to_string(inputRanges.size()) + " input ranges for " +
				       std::to_string(layers.size()) + " layers");
	for (std::size_t l = 0; l < layers.size(); ++l) {
		const MlpLayerF32 &layer = layers[l];
		if (!(inputRanges[l] > 0.0f) || !std::isfinite(inputRanges[l]))
			return invalidArgument(prefix + " layer " + std::to_string(l) + ": input range must be positive and finite");
		std::vector<std::int8_t> q(layer.weight.size());
		std::vector<float> scale(layer.outputs);
		for (int c = 0; c < layer.outputs; ++c) {
			const float *row = layer.weight.data() + static_cast<std::size_t>(c) * layer.inputs;
			float m = 0.0f;
			for (int k = 0; k < layer.inputs; ++k)
				m = std::max(m, std::fabs(row[k]));
			scale[c] = m > 0.0f ? m / 127.0f : 1.0f;
			for (int k = 0; k < layer.inputs; ++k)
				q[static_cast<std::size_t>(c) * layer.inputs + k] =
					static_cast<std::int8_t>(std::clamp(std::nearbyint(row[k] / scale[c]), -127.0f, 127.0f));
		}
		const float range[1] = { inputRanges[l] };
		Status s = file.add(layerName(prefix, l, "weight"), DType::S8, { layer.outputs, layer.inputs },
				    std::span<const std::int8_t>(q));
		if (s)
			s = file.add(layerName(prefix, l, "weight_scale"), DType::F32, { layer.outputs }, std::span<const float>(scale));
		if (s)
			s = file.add(layerName(prefix, l, "bias"), DType::F32, { layer.outputs }, std::span<const float>(layer.bias));
		if (s)
			s = file.add(layerName(prefix, l, "input_range"), DType::F32, { 1 }, std::span<const float>(range));
		if (!s)
			return s;
	}
	if (!net.logitSkip())
		return Status::ok();
	const float on[1] = { 1.0f };
	return file.add(prefix + ".logit_skip", DType::F32, { 1 }, std::span<const float>(on));
}

Result<MlpS8> MlpS8::load(const ModelFile &file, std::string_view prefix, int inputs, int outputs, const KernelSet &kernels)
{
	const std::string where = "model '" + file.source() + "': network '" + std::string(prefix) + "'";
	std::size_t count = 0;
	while (file.find(layerName(prefix, count, "weight")))
		++count;
	if (count == 0)
		return invalidArgument(where + " is missing");
	if (count > static_cast<std::size_t>(kMaxMlpLayers))
		return invalidArgument(where + " has " + std::to_string(count) + " layers, at most " + std::to_string(kMaxMlpLayers));
	MlpS8 net;
	net.kernels_ = &kernels;
	net.inputs_ = inputs;
	net.outputs_ = outputs;
	std::vector<float> inScale(count);
	std::vector<int> sizes(count + 1);
	for (std::size_t l = 0; l < count; ++l) {
		const Tensor *w = file.find(layerName(prefix, l, "weight"));
		if (w->shape.size() != 2)
			return invalidArgument(where + ": '" + w->name + "' is " + w->shapeText() + ", expected [out, in]");
		const int out = w->shape[0], in = w->shape[1];
		if (l == 0 && in != inputs)
			return invalidArgument(where + " takes " + std::to_string(in) + " inputs, expected " + std::to_string(inputs));
		if (l > 0 && in != sizes[l])
			return invalidArgument(where + ": layer " + std::to_string(l) + " takes " + std::to_string(in) +
					       " inputs but the layer before gives " + std::to_string(sizes[l]));
		if (padded(out) > kMaxMlpWidth || padded(in) > kMaxMlpWidth || out <= 0)
			return invalidArgument(where + ": layer " + std::to_string(l) + " is wider than " + std::to_string(kMaxMlpWidth));
		sizes[l] = in;
		sizes[l + 1] = out;
		auto range = readScales(file, layerName(prefix, l, "input_range"), 1);
		if (!range)
			return range.status();
		inScale[l] = (*range)[0] / 32767.0f;
	}
	if (sizes[count] != outputs)
		return invalidArgument(where + " gives " + std::to_string(sizes[count]) + " outputs, expected " + std::to_string(outputs));
	net.inputScale_ = inScale[0];
	const std::string skipName = std::string(prefix) + ".logit_skip";
	if (file.find(skipName)) {
		auto flag = readFloats(file, skipName, { 1 });
		if (!flag)
			return flag.status();
		if ((*flag)[0] != 1.0f)
			return invalidArgument(where + ": '" + skipName + "' is " + std::to_string((*flag)[0]) + ", expected 1");
		if (inputs != outputs)
			return invalidArgument(where + " has a logit skip but maps " + std::to_string(inputs) + " inputs to " +
					       std::to_string(outputs) + " outputs");
		net.logitSkip_ = true;
	}
	for (std::size_t l = 0; l < count; ++l) {
		const int in = sizes[l], out = sizes[l + 1];
		auto q = readWeightsS8(file, layerName(prefix, l, "weight"), { out, in });
		auto ws = readScales(file, layerName(prefix, l, "weight_scale"), out);
		auto bias = readFloats(file, layerName(prefix, l, "bias"), { out });
		if (!q)
			return q.status();
		if (!ws)
			return ws.status();
		if (!bias)
			return bias.status();
		Layer layer;
		layer.inputs = padded(in);
		layer.outputs = padded(out);
		std::vector<std::int8_t> w(static_cast<std::size_t>(layer.outputs) * layer.inputs, 0);
		for (int c = 0; c < out; ++c)
			std::copy_n(q->data() + static_cast<std::size_t>(c) * in, in,
				    w.data() + static_cast<std::size_t>(c) * layer.inputs);
		layer.packed.resize(kernels.pointwisePackedSize(layer.outputs, layer.inputs));
		kernels.packPointwise(w.data(), layer.outputs, layer.inputs, layer.packed.data());
		layer.bias.assign(layer.outputs, 0);
		layer.multipliers.assign(layer.outputs, 0.0f);
		const bool last = l + 1 == count;
		for (int c = 0; c < out; ++c) {
			const double accScale = static_cast<double>(inScale[l]) * (*ws)[c];
			const double qb = std::nearbyint((*bias)[c] / accScale);
			if (std::fabs(qb) > static_cast<double>(1 << 30))
				return invalidArgument(where + ": layer " + std::to_string(l) + " bias " + std::to_string(c) +
						       " does not fit the accumulator at this weight and input scale");
			layer.bias[c] = static_cast<std::int32_t>(qb);
			layer.multipliers[c] = static_cast<float>(last ? accScale : accScale / inScale[l + 1]);
			if (!std::isfinite(layer.multipliers[c]) || layer.multipliers[c] <= 0.0f)
				return invalidArgument(where + ": layer " + std::to_string(l) + " has a requantisation out of range");
		}
		net.layers_.push_back(std::move(layer));
	}
	return net;
}

void MlpS8::run(const float *in, float *out) noexcept
{
	const float limit = inputScale_ * 32767.0f, toQ = 1.0f / inputScale_;
	for (int k = 0; k < inputs_; ++k)
		bufA_[k] = static_cast<std::int16_t>(std::nearbyint(std::clamp(in[k], -limit, limit) * toQ));
	std::fill(bufA_.begin() + inputs_, bufA_.begin() + layers_.front().inputs, std::int16_t { 0 });
	if (logitSkip_) // of the input as the layers see it: the same on every kernel path
		for (int k = 0; k < inputs_; ++k)
			skip_[k] = skipLogit(static_cast<float>(bufA_[k]) * inputScale_);
	std::int16_t *x = bufA_.data(), *y = bufB_.data();
	for (std::size_t l = 0; l + 1 < layers_.size(); ++l) {
		const Layer &layer = layers_[l];
		kernels_->pointwiseConvS16(x, 1, layer.inputs, layer.packed.data(), layer.bias.data(), layer.outputs,
					   layer.multipliers.data(), true, y);
		std::swap(x, y);
	}
	const Layer &last = layers_.back();
	kernels_->fullyConnectedS16(x, last.inputs, last.packed.data(), last.bias.data(), last.outputs, last.multipliers.data(),
				    logits_.data());
	if (logitSkip_)
		for (int c = 0; c < outputs_; ++c)
			logits_[c] += skip_[c];
	for (int c = 0; c < outputs_; ++c)
		out[c] = sigmoidFromTable(logits_[c]);
}

} // namespace moodcam::nn
