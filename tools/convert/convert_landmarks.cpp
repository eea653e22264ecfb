// moodcam-convert-landmarks: face-api's 68-point landmark weights → the box's model file.
//
// Reads the weights manifest and .bin of @vladmandic/face-api, dequantises them (value = q·scale +
// min), writes them under face-api's names (float network), then calibrates activation ranges
// with the float network on the faces of the given photos and adds the int8-weight network
// under "q/" (terms in core/nn/kernels/kernels.hpp).
#include "core/face/face_crop.hpp"
#include "core/nn/landmark_net.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cascade_face_detector.hpp"
#include "tools/convert/face_api_import.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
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

struct Args {
	std::string manifest, weights, detector, out;
	std::vector<std::string> calibration;
};

[[noreturn]] void die(const std::string &message)
{
	std::fprintf(stderr, "moodcam-convert-landmarks: error: %s\n", message.c_str());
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
		else if (k == "--detector")
			a.detector = value();
		else if (k == "--out")
			a.out = value();
		else if (k == "--help") {
			std::printf("usage: moodcam-convert-landmarks --manifest M.json --weights W.bin --detector CASCADE.xml --out "
				    "OUT.mcm PHOTO...\n");
			std::exit(0);
		} else if (!k.empty() && k[0] == '-')
			die("unknown option '" + k + "'");
		else
			a.calibration.push_back(k);
	}
	if (a.manifest.empty() || a.weights.empty() || a.detector.empty() || a.out.empty() || a.calibration.empty())
		die("--manifest, --weights, --detector, --out and at least one calibration photo are required (see --help)");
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

std::vector<std::int32_t> quantiseBias(const std::vector<float> &bias, float inScale, const std::vector<float> &wScales)
{
	std::vector<std::int32_t> q(bias.size());
	for (std::size_t i = 0; i < bias.size(); ++i) {
		const double v = std::round(static_cast<double>(bias[i]) / (static_cast<double>(inScale) * wScales[i]));
		q[i] = static_cast<std::int32_t>(std::clamp(v, -1073741824.0, 1073741824.0));
	}
	return q;
}

void addScale(ModelFile &m, const std::string &name, float s) { check(m.add(name, DType::F32, { 1 }, std::span<const float>(&s, 1))); }

ActivationRanges calibrate(LandmarkNetF32 &net, const Args &a, int &faces)
{
	auto detector = CascadeFaceDetector::open(a.detector, CascadeSettings { 0.03f, 0.3f, 1.1, 4 });
	check(detector.status());
	ActivationRanges ranges;
	std::vector<float> rgb(kLandmarkInputValues);
	float out[kLandmarkOutputs];
	faces = 0;
	for (const std::string &path : a.calibration) {
		cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
		if (img.empty())
			die("calibration photo '" + path + "' cannot be read");
		const ImageView view = packedView(img.data, PixelFormat::Bgr888, img.cols, img.rows);
		FaceBox boxes[16];
		const int n = (*detector)->detect(view, nullptr, boxes, 16);
		for (int i = 0; i < n; ++i) {
			// The detector's framing, then the tracker's framing from those landmarks, each jittered.
			FaceSquare sq = squareFromDetection(boxes[i]);
			for (int pass = 0; pass < 2; ++pass) {
				for (float jitter : { 1.0f, 0.9f, 1.1f }) {
					FaceSquare j { sq.x + 0.5f * sq.side * (1 - jitter), sq.y + 0.5f * sq.side * (1 - jitter),
						       sq.side * jitter };
					sampleSquare(view, j, kLandmarkInputSize, rgb.data());
					normaliseForLandmarks(rgb.data(), kLandmarkInputValues, rgb.data());
					net.run(rgb.data(), out, &ranges);
				}
				Landmarks l;
				for (int p = 0; p < 68; ++p)
					l[p] = { sq.x + out[2 * p] * sq.side, sq.y + out[2 * p + 1] * sq.side };
				sq = squareFromLandmarks(l);
			}
			++faces;
		}
	}
	if (faces == 0)
		die("no face found in the calibration photos");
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
	auto net = LandmarkNetF32::load(model);
	check(net.status());
	int faces = 0;
	const ActivationRanges r = calibrate(*net, a, faces);

	addScale(model, "q/input_scale", kInputScale);
	float prevScale = kInputScale;
	for (int b = 0; b < kNumDenseBlocks; ++b) {
		const DenseBlockSpec &spec = kDenseBlocks[b];
		const float blockScale = kHeadroom * r.block[b] / 32767.0f;
		addScale(model, "q/b" + std::to_string(b) + "/scale", blockScale);
		for (int l = 0; l < 4; ++l) {
			const int cin = l == 0 ? spec.cin : spec.cout;
			const float inScale = l == 0 ? prevScale : blockScale;
			const std::string prefix = "dense" + std::to_string(b) + "/conv" + std::to_string(l) + "/";
			const std::vector<float> bias = tensorValues(model, prefix + "bias");
			if (b == 0 && l == 0) {
				const Quantised w = quantiseRows(transposeToRows(tensorValues(model, prefix + "filters"), 27, spec.cout),
								 spec.cout, 27);
				check(model.add(quantName(b, l, "weights"), DType::S8, { spec.cout, 27 },
						std::span<const std::int8_t>(w.q)));
				check(model.add(quantName(b, l, "scales"), DType::F32, { spec.cout }, std::span<const float>(w.scales)));
				const auto qb = quantiseBias(bias, inScale, w.scales);
				check(model.add(quantName(b, l, "bias"), DType::S32, { spec.cout }, std::span<const std::int32_t>(qb)));
				continue;
			}
			// Depthwise [3][3][c][1] is already [9][c]; per-channel scales run over the 9 taps.
			const std::vector<float> dw = transposeToRows(tensorValues(model, prefix + "depthwise_filter"), 9, cin);
			const Quantised dq = quantiseRows(dw, cin, 9);
			std::vector<std::int8_t> dwTaps(9 * cin);
			for (int c = 0; c < cin; ++c)
				for (int t = 0; t < 9; ++t)
					dwTaps[t * cin + c] = dq.q[c * 9 + t];
			const float dwScale = kHeadroom * r.depthwise[b][l] / 32767.0f;
			check(model.add(quantName(b, l, "dw_weights"), DType::S8, { 9, cin }, std::span<const std::int8_t>(dwTaps)));
			check(model.add(quantName(b, l, "dw_scales"), DType::F32, { cin }, std::span<const float>(dq.scales)));
			addScale(model, quantName(b, l, "dw_act_scale"), dwScale);
			const Quantised pw = quantiseRows(transposeToRows(tensorValues(model, prefix + "pointwise_filter"), cin, spec.cout),
							  spec.cout, cin);
			check(model.add(quantName(b, l, "pw_weights"), DType::S8, { spec.cout, cin }, std::span<const std::int8_t>(pw.q)));
			check(model.add(quantName(b, l, "pw_scales"), DType::F32, { spec.cout }, std::span<const float>(pw.scales)));
			const auto qb = quantiseBias(bias, dwScale, pw.scales);
			check(model.add(quantName(b, l, "bias"), DType::S32, { spec.cout }, std::span<const std::int32_t>(qb)));
		}
		prevScale = blockScale;
	}
	const Quantised fc = quantiseRows(transposeToRows(tensorValues(model, "fc/weights"), 256, kLandmarkOutputs), kLandmarkOutputs, 256);
	check(model.add("q/fc/weights", DType::S8, { kLandmarkOutputs, 256 }, std::span<const std::int8_t>(fc.q)));
	check(model.add("q/fc/scales", DType::F32, { kLandmarkOutputs }, std::span<const float>(fc.scales)));
	const auto fb = quantiseBias(tensorValues(model, "fc/bias"), prevScale, fc.scales);
	check(model.add("q/fc/bias", DType::S32, { kLandmarkOutputs }, std::span<const std::int32_t>(fb)));

	check(model.writeFile(a.out));
	std::printf("moodcam-convert-landmarks: wrote %s (%zu tensors, calibrated on %d faces in %zu photos)\n", a.out.c_str(),
		    model.tensors().size(), faces, a.calibration.size());
	return 0;
}
