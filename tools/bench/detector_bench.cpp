// detect/cnn benchmarks: the TinyFaceDetector on a framed video call, per input size and kernel path.
#include "core/face/cnn_face_detector.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <memory>

namespace moodcam {
namespace {

constexpr const char *kModel = MOODCAM_MODEL_DIR "/detector.mcm";
constexpr const char *kPhoto = MOODCAM_SOURCE_DIR "/../shared/faces/obama.jpg";

// A call framing of the portrait: the face (about 310 px high in the photo, centred near
// (488, 264)) a third of the frame high, centred in it; edge pixels repeat past the photo.
cv::Mat callFrame(const cv::Mat &photo, int w, int h)
{
	const double s = h / 3.0 / 310.0;
	cv::Mat scaled;
	cv::resize(photo, scaled, cv::Size(), s, s, cv::INTER_AREA);
	const int left = static_cast<int>(488 * s) - w / 2, top = static_cast<int>(264 * s) - h / 2;
	cv::Mat padded;
	cv::copyMakeBorder(scaled, padded, std::max(0, -top), std::max(0, top + h - scaled.rows), std::max(0, -left),
			   std::max(0, left + w - scaled.cols), cv::BORDER_REPLICATE);
	return padded(cv::Rect(std::max(0, left), std::max(0, top), w, h)).clone();
}

void detectCnn(benchmark::State &state, const nn::KernelSet *kernels)
{
	const cv::Mat photo = cv::imread(kPhoto, cv::IMREAD_COLOR);
	CnnFaceDetectorSettings settings;
	settings.inputSize = static_cast<int>(state.range(2));
	settings.kernels = kernels;
	auto d = CnnFaceDetector::open(kModel, settings);
	if (!kernels || photo.empty() || !d) {
		state.SkipWithError(!kernels ? "kernel path not available on this CPU"
					     : (photo.empty() ? "no portrait in ../shared/faces" : d.status().message().c_str()));
		return;
	}
	cv::Mat frame = callFrame(photo, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
	const ImageView view = packedView(frame.data, PixelFormat::Bgr888, frame.cols, frame.rows);
	FaceBox box;
	int found = 0;
	for (auto _ : state)
		found += (*d)->detect(view, nullptr, &box, 1);
	if (found == 0)
		state.SkipWithError("no face found");
}

} // namespace

// Args: frame width, height, input size S. S = 416 is the default.
BENCHMARK_CAPTURE(detectCnn, best, &nn::bestKernels())
	->Name("detect/cnn")
	->Args({ 640, 480, 416 })
	->Args({ 1280, 720, 416 })
	->Args({ 640, 480, 320 })
	->Args({ 1280, 720, 320 })
	->Args({ 1280, 720, 640 })
	->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(detectCnn, reference, &nn::referenceKernels())
	->Name("detect/cnn_reference")
	->Args({ 640, 480, 416 })
	->Unit(benchmark::kMillisecond);

} // namespace moodcam
