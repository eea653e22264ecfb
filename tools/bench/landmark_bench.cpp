// landmarks/, detect/ and track/ benchmarks: the int8 network on each kernel path, our float
// network, OpenCV DNN running the same network (one thread), LBP detection, one tracked frame.
#include "core/face/face_crop.hpp"
#include "core/face/face_tracker.hpp"
#include "core/nn/landmark_net.hpp"
#include "platform/vision/cascade_face_detector.hpp"
#include "tools/bench/opencv_landmark_net.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <memory>

namespace moodcam {
namespace {

constexpr const char *kModel = MOODCAM_MODEL_DIR "/landmarks.mcm";
constexpr const char *kPhoto = MOODCAM_ASSET_DIR "/astronaut.png";
constexpr const char *kDetector = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";

struct Assets {
	std::unique_ptr<nn::ModelFile> model;
	cv::Mat photo;
	std::vector<float> input; // the astronaut's face square, normalised
	FaceSquare square;
};

const Assets *assets()
{
	static const Assets a = [] {
		Assets a;
		auto m = nn::ModelFile::readFile(kModel);
		a.photo = cv::imread(kPhoto, cv::IMREAD_COLOR);
		auto d = CascadeFaceDetector::open(kDetector, CascadeSettings { 0.03f, 0.3f, 1.1, 4 }); // a photo, not a call
		if (!m || a.photo.empty() || !d)
			return a;
		FaceBox box;
		if ((*d)->detect(packedView(a.photo.data, PixelFormat::Bgr888, a.photo.cols, a.photo.rows), nullptr, &box, 1) < 1)
			return a;
		a.model = std::make_unique<nn::ModelFile>(std::move(*m));
		a.square = squareFromDetection(box);
		a.input.resize(nn::kLandmarkInputValues);
		sampleSquare(packedView(a.photo.data, PixelFormat::Bgr888, a.photo.cols, a.photo.rows), a.square, nn::kLandmarkInputSize,
			     a.input.data());
		normaliseForLandmarks(a.input.data(), nn::kLandmarkInputValues, a.input.data());
		return a;
	}();
	return a.model ? &a : nullptr;
}

void int8Network(benchmark::State &state, const nn::KernelSet *kernels)
{
	const Assets *a = assets();
	if (!a || !kernels) {
		state.SkipWithError(!a ? "model or photo missing (build natively, run tools/setup.sh)"
				       : "kernel path not available on this CPU");
		return;
	}
	auto net = nn::LandmarkNetS8::load(*a->model, *kernels);
	if (!net) {
		state.SkipWithError(net.status().message().c_str());
		return;
	}
	float out[nn::kLandmarkOutputs];
	for (auto _ : state) {
		(*net)->setInput(a->input.data());
		(*net)->run(out);
		benchmark::DoNotOptimize(out);
	}
}

void estimateFace(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("model or photo missing");
		return;
	}
	auto e = LandmarkEstimator::load(*a->model);
	if (!e) {
		state.SkipWithError(e.status().message().c_str());
		return;
	}
	const ImageView view = packedView(const_cast<std::uint8_t *>(a->photo.data), PixelFormat::Bgr888, a->photo.cols, a->photo.rows);
	Landmarks l;
	for (auto _ : state) {
		(*e)->estimate(view, a->square, l);
		benchmark::DoNotOptimize(l);
	}
	state.SetLabel((*e)->kernels().name);
}

void floatNetwork(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("model or photo missing");
		return;
	}
	auto net = nn::LandmarkNetF32::load(*a->model);
	float out[nn::kLandmarkOutputs];
	for (auto _ : state) {
		net->run(a->input.data(), out);
		benchmark::DoNotOptimize(out);
	}
}

void openCvNetwork(benchmark::State &state)
{
	const Assets *a = assets();
	if (!a) {
		state.SkipWithError("model or photo missing");
		return;
	}
	cv::setNumThreads(1); // one core, like ours
	auto net = buildOpenCvLandmarkNet(*a->model);
	if (!net) {
		state.SkipWithError(net.status().message().c_str());
		return;
	}
	float out[nn::kLandmarkOutputs];
	runOpenCvLandmarkNet(*net, a->input.data(), out); // first run plans the layers
	for (auto _ : state) {
		runOpenCvLandmarkNet(*net, a->input.data(), out);
		benchmark::DoNotOptimize(out);
	}
}

// A video-call framing of the astronaut: head and shoulders (her face is about a quarter of the
// picture's height), scaled to fill a frame of the given size.
cv::Mat frameOf(const Assets &a, int w, int h)
{
	// Head and shoulders of the 512×512 photo at the frame's aspect ratio (400 wide).
	const cv::Rect call(60, 0, 400, 400 * h / w);
	cv::Mat frame;
	cv::resize(a.photo(call), frame, cv::Size(w, h), 0, 0, cv::INTER_AREA);
	return frame;
}

void detectFace(benchmark::State &state)
{
	const Assets *a = assets();
	auto d = CascadeFaceDetector::open(kDetector);
	if (!a || !d) {
		state.SkipWithError("model, photo or cascade missing");
		return;
	}
	cv::Mat frame = frameOf(*a, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
	const ImageView view = packedView(frame.data, PixelFormat::Bgr888, frame.cols, frame.rows);
	FaceBox box;
	int found = 0;
	for (auto _ : state)
		found += (*d)->detect(view, nullptr, &box, 1);
	if (found == 0)
		state.SkipWithError("no face found");
}

void trackFrame(benchmark::State &state)
{
	const Assets *a = assets();
	auto d = CascadeFaceDetector::open(kDetector);
	if (!a || !d) {
		state.SkipWithError("model, photo or cascade missing");
		return;
	}
	auto e = LandmarkEstimator::load(*a->model);
	cv::Mat frame = frameOf(*a, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
	const ImageView view = packedView(frame.data, PixelFormat::Bgr888, frame.cols, frame.rows);
	FaceTracker tracker(**d, **e);
	FaceResult r;
	std::int64_t t = 0;
	tracker.process(view, t, r);
	int lost = 0;
	for (auto _ : state) {
		tracker.process(view, t += 33'333'333, r);
		lost += !r.found;
	}
	state.counters["detections"] = tracker.detections();
	if (lost)
		state.SkipWithError("the track was lost");
}

} // namespace

BENCHMARK_CAPTURE(int8Network, reference, &nn::referenceKernels())->Name("landmarks/int8_reference")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(int8Network, avx2, nn::avx2Kernels())->Name("landmarks/int8_avx2")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(int8Network, neon, nn::neonKernels())->Name("landmarks/int8_neon")->Unit(benchmark::kMillisecond);
BENCHMARK(estimateFace)->Name("landmarks/estimate_face")->Unit(benchmark::kMillisecond);
BENCHMARK(floatNetwork)->Name("landmarks/float_ours")->Unit(benchmark::kMillisecond);
BENCHMARK(openCvNetwork)->Name("landmarks/float_opencv_dnn")->Unit(benchmark::kMillisecond);
BENCHMARK(detectFace)->Name("detect/lbp_cascade")->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMillisecond);
BENCHMARK(trackFrame)->Name("track/tracked_frame")->Args({ 640, 480 })->Args({ 1280, 720 })->Unit(benchmark::kMillisecond);

} // namespace moodcam
