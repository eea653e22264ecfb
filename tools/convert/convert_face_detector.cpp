// moodcam-convert-face-detector: face-api's TinyFaceDetector weights → the box's model file.
//
// Reads the weights manifest and .bin of @vladmandic/face-api, dequantises them (value = q·scale +
// min), writes them under face-api's names (float network) with the box anchors, then calibrates
// activation ranges with the float network on whole photos at several input sizes and adds the
// int8-weight network under "q/" (terms in core/nn/kernels/kernels.hpp).
#include "core/face/cnn_face_detector.hpp"
#include "core/nn/face_detector_net.hpp"
#include "core/nn/model_file.hpp"
#include "tools/convert/face_api_import.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

using namespace moodcam;
using namespace moodcam::nn;
using moodcam::convert::Quantised;
using moodcam::convert::quantiseRows;
using moodcam::convert::transposeToRows;

namespace {

// Activation scales leave this factor of headroom over the largest calibrated value.
constexpr float kHeadroom = 2.0f;
constexpr float kInputScale = 1.0f / (255.0f * 128.0f);
// face-api's BOX_ANCHORS (src/tinyFaceDetector/const.ts), in cells.
constexpr float kAnchors[kDetectorAnchors][2] = {
	{ 1.603231f, 2.094468f }, { 6.041143f, 7.080126f }, { 2.882459f, 3.518061f }, { 4.266906f, 5.178857f }, { 9.041765f, 10.66308f },
};
// Input sizes the calibration runs at (the detector's useful range).
constexpr int kCalibrationSizes[] = { 224, 320, 416, 512 };

struct Args {
	std::string manifest, weights, out;
	std::vector<std::string> calibration;
};

[[noreturn]] void die(const std::string &message)
{
	std::fprintf(stderr, "moodcam-convert-face-detector: error: %s\n", message.c_str());
	std::exit(1);
}

void check(const Status &s)
{
	if (!s)
		die(s.message());
}

Args parseArgs(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		auto value = [&]() -> std::string {
			if (i + 1 >= argc)
				die(k + " needs a value");
			return argv[++i];
		};
		if (k == "--manifest")
			a.manifest = value();
		else if (k == "--weights")
			a.weights = value();
		else if (k == "--out")
			a.out = value();
		else if (k == "--help") {
			std::printf("usage: moodcam-convert-face-detector --manifest M.json --weights W.bin --out OUT.mcm PHOTO...\n");
			std::exit(0);
		} else if (!k.empty() && k[0] == '-')
			die("unknown option '" + k + "'");
		else
			a.calibration.push_back(k);
	}
	if (a.manifest.empty() || a.weights.empty() || a.out.empty() || a.calibration.empty())
		die("--manifest, --weights, --out and at least one calibration photo are required (see --help)");
	return a;
}

std::vector<float> tensorValues(const ModelFile &m, const std::string &name)
{
	const Tensor *t = m.find(name);
	if (!t)
		die("tensor '" + name + "' is missing");
	auto v = t->as<float>();
	return { v.begin(), v.end() };
}

// The loader's bound (kernels.hpp): |q_b| ≤ 2^24. A model past it would need a coarser input scale.
std::vector<std::int32_t> quantiseBias(const std::string &name, const std::vector<float> &bias, float inScale,
				       const std::vector<float> &wScales)
{
	std::vector<std::int32_t> q(bias.size());
	for (std::size_t i = 0; i < bias.size(); ++i) {
		const double v = std::round(static_cast<double>(bias[i]) / (static_cast<double>(inScale) * wScales[i]));
		if (std::fabs(v) > 16777216.0)
			die("bias " + std::to_string(i) + " of '" + name + "' quantises beyond ±2^24");
		q[i] = static_cast<std::int32_t>(v);
	}
	return q;
}

void addScale(ModelFile &m, const std::string &name, float s) { check(m.add(name, DType::F32, { 1 }, std::span<const float>(&s, 1))); }

DetectorRanges calibrate(FaceDetectorNetF32 &net, const Args &a, int &runs)
{
	DetectorRanges ranges;
	std::vector<float> input, out;
	runs = 0;
	for (const std::string &path : a.calibration) {
		cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
		if (img.empty())
			die("calibration photo '" + path + "' cannot be read");
		const ImageView view = packedView(img.data, PixelFormat::Bgr888, img.cols, img.rows);
		const PixelRect whole { 0, 0, img.cols, img.rows };
		for (int size : kCalibrationSizes) {
			int h = 0, w = 0;
			detectorInputShape(whole, size, h, w);
			input.resize(static_cast<std::size_t>(h) * w * 3);
			const DetectorShape shape = DetectorShape::of(h, w);
			out.resize(static_cast<std::size_t>(shape.cellsH()) * shape.cellsW() * kDetectorOutputStride);
			sampleDetectorInput(view, whole, size, h, w, input.data());
			net.run(input.data(), h, w, out.data(), &ranges);
			++runs;
		}
	}
	return ranges;
}

} // namespace

int main(int argc, char **argv)
{
	const Args a = parseArgs(argc, argv);
	auto imported = convert::importFaceApi(a.manifest, a.weights);
	if (!imported)
		die(imported.status().message());
	ModelFile model = std::move(*imported);
	check(model.add("tiny_face/anchors", DType::F32, { kDetectorAnchors, 2 },
			std::span<const float>(&kAnchors[0][0], 2 * kDetectorAnchors)));
	auto net = FaceDetectorNetF32::load(model);
	check(net.status());
	int runs = 0;
	const DetectorRanges r = calibrate(*net, a, runs);

	addScale(model, "q/input_scale", kInputScale);
	float prevScale = kInputScale;
	for (int i = 0; i < kDetectorConvs; ++i) {
		const int cin = kDetectorChannels[i], cout = kDetectorChannels[i + 1];
		const std::string prefix = "conv" + std::to_string(i) + "/";
		const std::vector<float> bias = tensorValues(model, prefix + "bias");
		const float outScale = kHeadroom * r.conv[i] / 32767.0f;
		addScale(model, detectorQuantName(i, "act_scale"), outScale);
		float pwInScale = prevScale;
		Quantised w;
		int inner = cin;
		if (i == 0) {
			inner = 27;
			w = quantiseRows(transposeToRows(tensorValues(model, prefix + "filters"), 27, cout), cout, 27);
		} else {
			// Depthwise [3][3][c][1] is [9][c]; per-channel scales run over the 9 taps.
			const Quantised dq =
				quantiseRows(transposeToRows(tensorValues(model, prefix + "depthwise_filter"), 9, cin), cin, 9);
			std::vector<std::int8_t> dwTaps(9 * cin);
			for (int c = 0; c < cin; ++c)
				for (int t = 0; t < 9; ++t)
					dwTaps[t * cin + c] = dq.q[c * 9 + t];
			const float dwScale = kHeadroom * r.depthwise[i] / 32767.0f;
			check(model.add(detectorQuantName(i, "dw_weights"), DType::S8, { 9, cin }, std::span<const std::int8_t>(dwTaps)));
			check(model.add(detectorQuantName(i, "dw_scales"), DType::F32, { cin }, std::span<const float>(dq.scales)));
			addScale(model, detectorQuantName(i, "dw_act_scale"), dwScale);
			pwInScale = dwScale;
			w = quantiseRows(transposeToRows(tensorValues(model, prefix + "pointwise_filter"), cin, cout), cout, cin);
		}
		check(model.add(detectorQuantName(i, "weights"), DType::S8, { cout, inner }, std::span<const std::int8_t>(w.q)));
		check(model.add(detectorQuantName(i, "scales"), DType::F32, { cout }, std::span<const float>(w.scales)));
		const auto qb = quantiseBias(prefix + "bias", bias, pwInScale, w.scales);
		check(model.add(detectorQuantName(i, "bias"), DType::S32, { cout }, std::span<const std::int32_t>(qb)));
		prevScale = outScale;
	}

	// Head: 512 → 25, padded with zero rows to 32 outputs (the kernels' block of 8).
	constexpr int kHeadIn = kDetectorChannels[kDetectorConvs];
	std::vector<float> head = transposeToRows(tensorValues(model, "conv8/filters"), kHeadIn, kDetectorOutputs);
	head.resize(static_cast<std::size_t>(kDetectorOutputStride) * kHeadIn, 0.0f);
	const Quantised hq = quantiseRows(head, kDetectorOutputStride, kHeadIn);
	std::vector<float> headBias = tensorValues(model, "conv8/bias");
	headBias.resize(kDetectorOutputStride, 0.0f);
	check(model.add("q/conv8/weights", DType::S8, { kDetectorOutputStride, kHeadIn }, std::span<const std::int8_t>(hq.q)));
	check(model.add("q/conv8/scales", DType::F32, { kDetectorOutputStride }, std::span<const float>(hq.scales)));
	const auto hb = quantiseBias("conv8/bias", headBias, prevScale, hq.scales);
	check(model.add("q/conv8/bias", DType::S32, { kDetectorOutputStride }, std::span<const std::int32_t>(hb)));

	// The int8 network must load from what was written.
	if (auto s8 = FaceDetectorNetS8::load(model, referenceKernels(), 416, 416); !s8)
		die(s8.status().message());
	check(model.writeFile(a.out));
	std::printf("moodcam-convert-face-detector: wrote %s (%zu tensors, calibrated on %zu photos, %d runs)\n", a.out.c_str(),
		    model.tensors().size(), a.calibration.size(), runs);
	return 0;
}
