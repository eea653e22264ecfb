// moodcam-demo-clip: a photo made to talk (speech re-rendered with the compositor, gentle head motion) as a video with ground truth.
//
// The photo is framed as a video call (tools/setup.sh's recipe: a 4:3 crop centred over a blurred,
// stretched copy), the 3D face is fitted to that base frame B, and every frame t re-renders B with
// the expression v_t = clamp₀¹(v0 + g·s_t): v0 the photo's own fitted expression, s_t a neutral
// talking person from the synthetic speech process (tools/train/expression_data.hpp), g a gain
// that keeps the photo's open smile from stretching too far (and the jaw limited softly). Then the whole frame moves by a 2D
// rotation about its centre and a translation (the old clip's sway). The truth CSV holds per frame
// v_t, the lip landmarks 48..67 of the target mesh projected and moved by the same warp, and the
// inter-ocular distance of the fit.
#include "core/composite/face_layers.hpp"
#include "core/face/face_stage.hpp"
#include "core/fit/fit_stage.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cascade_face_detector.hpp"
#include "platform/vision/cpu_compositor.hpp"
#include "tools/train/expression_data.hpp"

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

using namespace moodcam;

namespace {

// The old recipe's crop of the 512×512 photo (face and shoulders, 4:3).
constexpr int kCropX = 60, kCropY = 0, kCropWidth = 400, kCropHeight = 300;
constexpr int kReferenceHeight = 720; // the sizes below are for a 720-row frame and scale with it
// ffmpeg's boxblur=luma_radius=40:luma_power=3: a box of 81 px applied three times.
constexpr int kBlurRadius = 40, kBlurPasses = 3;
// Passes of B through the stages: the fit calibrates over 30 (FitSettings::initFrames), then the
// appearance takes 3 samples 5 frames apart; the rest lets the temporal terms settle.
constexpr int kFitPasses = 60;
// The speech process is tuned for a closed-mouth resting face; the photo already smiles with its
// teeth apart, so a full-strength jaw would stretch its mouth interior: scale the speech down and
// keep the jaw moderate. The blinks scale too: a closing lid is the photo's lid stretched, which
// beyond about half closed smears the lashes into a dark band.
constexpr float kSpeechGain = 0.5f;
constexpr float kMaxJawOpen = 0.25f;
constexpr int kFirstLip = 48, kLastLip = 67;

struct Args {
	std::string photo, modelDir, detector, out, truth;
	int frames = 150;
	double fps = 30.0;
	std::uint64_t seed = 1;
	int width = 1280, height = 720;
};

[[noreturn]] void die(const std::string &message, int code = 1)
{
	std::fprintf(stderr, "moodcam-demo-clip: error: %s\n", message.c_str());
	std::exit(code);
}

int usage(FILE *to)
{
	std::fprintf(to, "usage: moodcam-demo-clip --photo PHOTO --model-dir DIR --detector CASCADE.xml --out OUT.mp4 --truth OUT.csv\n"
			 "                         [--frames 150] [--fps 30] [--seed 1] [--size 1280x720]\n"
			 "Makes a clip of the photo's face talking (re-rendered with the 3D face model) with gentle head\n"
			 "motion, and a CSV of the truth per frame: the 53 expression weights, the lip landmarks 48..67 in\n"
			 "px and the inter-ocular distance. DIR holds landmarks.mcm and face_model.mcm.\n");
	return to == stdout ? 0 : 2;
}

long parseInteger(const std::string &option, const std::string &v, long min, long max)
{
	char *end = nullptr;
	const long n = std::strtol(v.c_str(), &end, 10);
	if (v.empty() || *end || n < min || n > max)
		die(option + " '" + v + "' must be a whole number in " + std::to_string(min) + ".." + std::to_string(max), 2);
	return n;
}

Args parseArgs(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		if (k == "--help" || k == "-h")
			std::exit(usage(stdout));
		if (k.empty() || k[0] != '-' || k.size() < 3) {
			std::fprintf(stderr, "moodcam-demo-clip: error: unexpected argument '%s'\n", k.c_str());
			std::exit(usage(stderr));
		}
		if (i + 1 >= argc)
			die(k + " needs a value", 2);
		const std::string v = argv[++i];
		if (k == "--photo")
			a.photo = v;
		else if (k == "--model-dir")
			a.modelDir = v;
		else if (k == "--detector")
			a.detector = v;
		else if (k == "--out")
			a.out = v;
		else if (k == "--truth")
			a.truth = v;
		else if (k == "--frames")
			a.frames = static_cast<int>(parseInteger(k, v, 1, 100000));
		else if (k == "--seed")
			a.seed = static_cast<std::uint64_t>(parseInteger(k, v, 0, 1L << 62));
		else if (k == "--fps") {
			char *end = nullptr;
			a.fps = std::strtod(v.c_str(), &end);
			if (v.empty() || *end || !(a.fps >= 1.0 && a.fps <= 240.0))
				die("--fps '" + v + "' must be a number in 1..240", 2);
		} else if (k == "--size") {
			const auto x = v.find('x');
			if (x == std::string::npos)
				die("--size '" + v + "' must be WIDTHxHEIGHT, e.g. 1280x720", 2);
			a.width = static_cast<int>(parseInteger(k + " width", v.substr(0, x), 64, 7680));
			a.height = static_cast<int>(parseInteger(k + " height", v.substr(x + 1), 64, 4320));
			// The compositor's pyramid halves the frame; the 4:3 crop must fit across.
			if (a.width % 16 || a.height % 16 || a.width * 3 < a.height * 4)
				die("--size '" + v + "' must have sides that are multiples of 16 and be at least 4:3 wide", 2);
		} else {
			std::fprintf(stderr, "moodcam-demo-clip: error: unknown option '%s'\n", k.c_str());
			std::exit(usage(stderr));
		}
	}
	const std::pair<const char *, const std::string *> required[] = { { "--photo", &a.photo },
									  { "--model-dir", &a.modelDir },
									  { "--detector", &a.detector },
									  { "--out", &a.out },
									  { "--truth", &a.truth } };
	for (const auto &[name, value] : required)
		if (value->empty()) {
			std::fprintf(stderr, "moodcam-demo-clip: error: %s is required\n", name);
			std::exit(usage(stderr));
		}
	return a;
}

// B: the crop scaled to the frame's height, centred over the whole photo stretched to the frame and blurred.
cv::Mat frameThePhoto(const cv::Mat &photo, int width, int height)
{
	// The recipe's crop is for a 512×512 photo; other sizes take the same fractions.
	const double sx = photo.cols / 512.0, sy = photo.rows / 512.0;
	const cv::Rect crop(static_cast<int>(std::lround(kCropX * sx)), static_cast<int>(std::lround(kCropY * sy)),
			    static_cast<int>(std::lround(kCropWidth * sx)), static_cast<int>(std::lround(kCropHeight * sy)));
	cv::Mat frame;
	cv::resize(photo, frame, cv::Size(width, height), 0.0, 0.0, cv::INTER_AREA);
	const int radius = std::max(1, static_cast<int>(std::lround(kBlurRadius * height / static_cast<double>(kReferenceHeight))));
	for (int i = 0; i < kBlurPasses; ++i)
		cv::blur(frame, frame, cv::Size(2 * radius + 1, 2 * radius + 1), cv::Point(-1, -1), cv::BORDER_REFLECT);
	const int fgWidth = height * kCropWidth / kCropHeight;
	cv::Mat fg;
	cv::resize(photo(crop & cv::Rect(0, 0, photo.cols, photo.rows)), fg, cv::Size(fgWidth, height), 0.0, 0.0, cv::INTER_CUBIC);
	fg.copyTo(frame(cv::Rect((width - fgWidth) / 2, 0, fgWidth, height)));
	return frame;
}

// The head's sway at time t (s) as a forward 2D affine map [2×3], px: rotation about the frame's
// centre (clockwise for a positive angle, as ffmpeg's rotate), then a translation.
cv::Matx23d swayAt(double t, int width, int height)
{
	const double scale = height / static_cast<double>(kReferenceHeight);
	const double angleDeg = 2.5 * std::sin(2.0 * std::numbers::pi * t / 2.6);
	const double dx = 15.0 * scale * std::sin(2.0 * std::numbers::pi * t / 3.0);
	const double dy = 6.0 * scale * std::sin(2.0 * std::numbers::pi * t / 2.2 + 1.0);
	// OpenCV's positive angle turns counter-clockwise on screen (y down).
	cv::Matx23d m = cv::getRotationMatrix2D(cv::Point2f(0.5f * (width - 1), 0.5f * (height - 1)), -angleDeg, 1.0);
	m(0, 2) += dx;
	m(1, 2) += dy;
	return m;
}

struct Fitted {
	fit::FitResult fit;
	fit::IdentityVector identity;
	fit::Appearance appearance;
};

// Runs B through the landmark and fit stages kFitPasses times: the fit calibrates and estimates the appearance.
Fitted fitTheFace(const Args &a, const cv::Mat &base, const fit::FaceModel &model)
{
	const std::string landmarks = a.modelDir + "/landmarks.mcm";
	auto landmarkFile = nn::ModelFile::readFile(landmarks);
	if (!landmarkFile)
		die("model dir '" + a.modelDir + "': " + landmarkFile.status().message());
	auto estimator = LandmarkEstimator::load(*landmarkFile);
	if (!estimator)
		die("'" + landmarks + "': " + estimator.status().message());
	auto detector = CascadeFaceDetector::open(a.detector);
	if (!detector)
		die(detector.status().message());
	FaceStage faceStage(std::move(*detector), std::move(*estimator));
	fit::FitStage fitStage(std::make_unique<fit::FaceModel>(model));
	PipelineSettings settings;
	settings.width = base.cols;
	settings.height = base.rows;
	settings.fps = a.fps;
	if (Status s = faceStage.configure(settings); !s)
		die(s.message());
	if (Status s = fitStage.configure(settings); !s)
		die(s.message());

	// The stages edit nothing, but each pass gets a fresh copy so that no stage can see another's trace.
	cv::Mat pixels = base.clone();
	Frame frame;
	frame.image = packedView(pixels.data, PixelFormat::Bgr888, pixels.cols, pixels.rows);
	frame.whole = frame.image;
	FrameContext ctx;
	int found = 0;
	for (int pass = 0; pass < kFitPasses; ++pass) {
		base.copyTo(pixels);
		frame.sequence = static_cast<std::uint64_t>(pass);
		ctx = FrameContext {};
		ctx.frame = &frame;
		faceStage.process(ctx);
		fitStage.process(ctx);
		found += ctx.face.found ? 1 : 0;
	}
	if (found == 0)
		die("'" + a.photo + "': no face found (detector '" + a.detector + "')");
	if (!ctx.fit.valid || !fitStage.fitter().calibrated() || !ctx.appearance)
		die("'" + a.photo + "': the 3D face did not fit the face found (" + std::to_string(found) + " of " +
		    std::to_string(kFitPasses) + " passes found it)");
	return { ctx.fit, fitStage.fitter().identity(), fitStage.appearance() };
}

std::string csvHeader()
{
	std::string h = "frame,time_s";
	for (const std::string &name : train::ictShapeNames())
		h += ',' + name;
	for (int l = kFirstLip; l <= kLastLip; ++l)
		h += ",lip_" + std::to_string(l) + "_x,lip_" + std::to_string(l) + "_y";
	return h + ",iod_px\n";
}

} // namespace

int main(int argc, char **argv)
{
	const Args a = parseArgs(argc, argv);

	// Our own messages name the file; OpenCV's warnings would only add a second line.
	cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
	std::error_code ec;
	if (!std::filesystem::is_regular_file(a.photo, ec))
		die("'" + a.photo + "': no such photo");
	for (const char *name : { "landmarks.mcm", "face_model.mcm" })
		if (!std::filesystem::is_regular_file(a.modelDir + "/" + name, ec))
			die("model dir '" + a.modelDir + "': no " + name + " (the native build converts the models)");
	const cv::Mat photo = cv::imread(a.photo, cv::IMREAD_COLOR);
	if (photo.empty())
		die("'" + a.photo + "': cannot read the photo (empty, corrupt or not an image)");
	const std::string faceModelPath = a.modelDir + "/face_model.mcm";
	auto faceFile = nn::ModelFile::readFile(faceModelPath);
	if (!faceFile)
		die("model dir '" + a.modelDir + "': " + faceFile.status().message());
	auto model = fit::FaceModel::load(*faceFile);
	if (!model)
		die("'" + faceModelPath + "': " + model.status().message());
	// The truth's columns are named by ictShapeNames(): the model must be in that order.
	if (model->expressionNames != train::ictShapeNames())
		die("'" + faceModelPath + "': its expression shapes are not the ICT Face Model's 53 in order");

	const cv::Mat base = frameThePhoto(photo, a.width, a.height);
	const Fitted fitted = fitTheFace(a, base, *model);
	const Point2f rightEye = meanPoint(fitted.fit.projected, 36, 41), leftEye = meanPoint(fitted.fit.projected, 42, 47);
	const double iodPx = std::hypot(leftEye.x - rightEye.x, leftEye.y - rightEye.y);

	// Gaze off: the eyes are holes in the mesh and keep the photo's, so the lids must not follow a gaze.
	train::SynthSettings synthSettings;
	synthSettings.fps = static_cast<float>(a.fps);
	synthSettings.gazeAmplitude = 0.0f;
	auto synth = train::ExpressionSynth::create(train::ictShapeNames(), synthSettings);
	if (!synth)
		die(synth.status().message());
	const train::ExpressionSequence speech = synth->generate(Expression::Neutral, a.frames, a.seed);
	const int jawOpen = model->expressionIndex("jawOpen"); // there: the names are ictShapeNames()

	const composite::CompositorSettings compositorSettings { a.width, a.height, 5 };
	composite::FaceLayerBuilder builder;
	if (Status s = builder.configure(*model, compositorSettings); !s)
		die(s.message());
	std::unique_ptr<composite::Compositor> compositor = composite::makeCpuCompositor();
	if (Status s = compositor->configure(compositorSettings); !s)
		die(s.message());

	cv::VideoWriter writer;
	if (!writer.open(a.out, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), a.fps, cv::Size(a.width, a.height)))
		die("'" + a.out + "': cannot open for writing an mp4v video");
	std::ofstream csv(a.truth);
	if (!csv)
		die("'" + a.truth + "': cannot open for writing");
	csv << csvHeader();

	transform::TransformResult result;
	result.valid = true;
	result.delayFrames = 1;
	result.source = fitted.fit.expression;
	result.rotation = fitted.fit.rotation;
	result.translation = fitted.fit.translation;
	result.focalPx = fitted.fit.focalPx;
	composite::FaceLayers layers;
	cv::Mat frame, moved;
	float jawMax = 0.0f;
	for (int t = 0; t < a.frames; ++t) {
		const fit::ExpressionVector &v0 = fitted.fit.expression;
		fit::ExpressionVector v = (v0 + kSpeechGain * speech.frames[t]).cwiseMax(0.0f).cwiseMin(1.0f);
		// The jaw saturates softly (c·tanh(d/c), c the room left below kMaxJawOpen) rather than
		// being cut, so the widest syllables still round off instead of holding flat.
		if (const float room = kMaxJawOpen - v0(jawOpen); room > 0.0f)
			v(jawOpen) = v0(jawOpen) + room * std::tanh(std::max(0.0f, v(jawOpen) - v0(jawOpen)) / room);
		else
			v(jawOpen) = v0(jawOpen);
		jawMax = std::max(jawMax, v(jawOpen));
		result.expression = v;
		base.copyTo(frame);
		if (!builder.build(fitted.identity, result, fitted.appearance, 1, 1.0f, layers))
			die("frame " + std::to_string(t) + ": the face projects outside the frame");
		if (!compositor->compose(layers, packedView(frame.data, PixelFormat::Bgr888, frame.cols, frame.rows)))
			die("frame " + std::to_string(t) + ": " + compositor->lastError());

		const double time = t / a.fps;
		const cv::Matx23d sway = swayAt(time, a.width, a.height);
		cv::warpAffine(frame, moved, sway, frame.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
		writer.write(moved);

		char buf[64];
		std::snprintf(buf, sizeof buf, "%d,%.4f", t, time);
		csv << buf;
		for (int j = 0; j < fit::kNumExpressions; ++j) {
			std::snprintf(buf, sizeof buf, ",%.4f", v(j));
			csv << buf;
		}
		const render::Camera &camera = layers.camera;
		for (int l = kFirstLip; l <= kLastLip; ++l) {
			const Eigen::Vector3f &p = layers.targetPositions[model->landmarkVertices[l]];
			const double x = camera.focalPx * p.x() / p.z() + camera.cx, y = camera.focalPx * p.y() / p.z() + camera.cy;
			std::snprintf(buf, sizeof buf, ",%.2f,%.2f", sway(0, 0) * x + sway(0, 1) * y + sway(0, 2),
				      sway(1, 0) * x + sway(1, 1) * y + sway(1, 2));
			csv << buf;
		}
		std::snprintf(buf, sizeof buf, ",%.2f\n", iodPx);
		csv << buf;
	}
	writer.release();
	csv.flush();
	if (!csv)
		die("'" + a.truth + "': writing failed");
	std::fprintf(stderr, "moodcam-demo-clip: %d frames %dx%d at %.3g fps, eye distance %.1f px, jawOpen up to %.2f\n", a.frames,
		     a.width, a.height, a.fps, iodPx, jawMax);
	return 0;
}
