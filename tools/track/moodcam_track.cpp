// moodcam-track VIDEO|IMAGE --out FILE.csv [--draw OUT]: the 3D face fit of every frame as a table.
//
// One row per frame: time, whether a face was fitted, yaw/pitch/roll in degrees, translation in
// cm, focal length in px, the 53 expression weights (columns named as the shapes) and the mean
// landmark reprojection error in px. A still image is calibrated on itself; a video over its first
// second. --draw writes the fitted mesh over the input (an image, or a video of the same rate).
#include "core/face/face_tracker.hpp"
#include "core/fit/face_fitter.hpp"
#include "core/fit/posed_face.hpp"
#include "core/nn/model_file.hpp"
#include "core/render/rasterizer.hpp"
#include "platform/vision/face_detectors.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

using namespace moodcam;

namespace {

struct Args {
	std::string input, out, draw;
	long maxFrames = -1;
	std::string model = MOODCAM_DEFAULT_MODEL_DIR "/landmarks.mcm";
	std::string faceModel = MOODCAM_DEFAULT_MODEL_DIR "/face_model.mcm";
	std::string detector = MOODCAM_DEFAULT_DETECTOR;
};

[[noreturn]] void die(const std::string &message, int code = 1)
{
	std::fprintf(stderr, "moodcam-track: error: %s\n", message.c_str());
	std::exit(code);
}

int usage(FILE *to)
{
	std::fprintf(to, "usage: moodcam-track VIDEO|IMAGE --out FILE.csv [--draw OUT] [--frames N] [--model landmarks.mcm]\n"
			 "                     [--face-model face_model.mcm] [--detector DETECTOR.mcm|CASCADE.xml]\n"
			 "Writes one CSV row per frame: time_s, face, yaw/pitch/roll_deg, tx/ty/tz_cm, focal_px,\n"
			 "the 53 expression weights, reprojection_px. --draw writes the fitted mesh over the input.\n");
	return to == stdout ? 0 : 2;
}

bool isImage(const std::string &path)
{
	std::string ext = std::filesystem::path(path).extension().string();
	for (char &c : ext)
		c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
	return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".ppm";
}

// The fitted mesh shaded grey (rasterized, half transparent), the detected landmarks (red) and
// the fitted ones (green).
void drawFit(cv::Mat &img, const fit::PosedFace &posed, const fit::FitResult &r, const FaceResult &face,
	     const render::Rasterizer &rasterizer, render::GBuffer &gbuffer)
{
	rasterizer.rasterize(posed.view(), fit::PosedFace::camera(r, img.cols, img.rows), gbuffer);
	const Eigen::Vector3f light = Eigen::Vector3f(-0.4f, -0.5f, -1.0f).normalized(); // towards the upper left
	for (int y = 0; y < img.rows; ++y)
		for (int x = 0; x < img.cols; ++x) {
			if (!gbuffer.covered(x, y))
				continue;
			const float shade = 0.25f + 0.75f * std::max(0.0f, gbuffer.normal[gbuffer.index(x, y)].dot(light));
			cv::Vec3b &p = img.at<cv::Vec3b>(y, x);
			for (int c = 0; c < 3; ++c)
				p[c] = static_cast<unsigned char>(0.45f * p[c] + 0.55f * 235.0f * shade);
		}
	const int radius = std::max(1, img.cols / 400);
	for (int l = 0; l < kNumLandmarks; ++l) {
		cv::circle(img, { static_cast<int>(face.landmarks[l].x), static_cast<int>(face.landmarks[l].y) }, radius,
			   cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA);
		cv::circle(img, { static_cast<int>(r.projected[l].x), static_cast<int>(r.projected[l].y) }, radius, cv::Scalar(0, 255, 0),
			   cv::FILLED, cv::LINE_AA);
	}
}

} // namespace

int main(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		const auto value = [&](std::string &to) {
			if (i + 1 >= argc)
				die(k + " needs a value", 2);
			to = argv[++i];
		};
		if (k == "--help" || k == "-h")
			return usage(stdout);
		if (k == "--out")
			value(a.out);
		else if (k == "--draw")
			value(a.draw);
		else if (k == "--model")
			value(a.model);
		else if (k == "--frames") {
			std::string v;
			value(v);
			char *end = nullptr;
			a.maxFrames = std::strtol(v.c_str(), &end, 10);
			if (v.empty() || *end || a.maxFrames < 1)
				die("--frames '" + v + "' must be a positive number", 2);
		} else if (k == "--face-model")
			value(a.faceModel);
		else if (k == "--detector")
			value(a.detector);
		else if (k.size() > 1 && k[0] == '-') {
			std::fprintf(stderr, "moodcam-track: error: unknown option '%s'\n", k.c_str());
			return usage(stderr);
		} else if (a.input.empty())
			a.input = k;
		else
			die("one input only ('" + a.input + "' and '" + k + "')", 2);
	}
	if (a.input.empty() || a.out.empty())
		return usage(stderr);

	auto landmarkFile = nn::ModelFile::readFile(a.model);
	if (!landmarkFile)
		die(landmarkFile.status().message());
	auto estimator = LandmarkEstimator::load(*landmarkFile);
	if (!estimator)
		die(estimator.status().message());
	auto faceFile = nn::ModelFile::readFile(a.faceModel);
	if (!faceFile)
		die(faceFile.status().message());
	auto model = fit::FaceModel::load(*faceFile);
	if (!model)
		die(model.status().message());

	const bool still = isImage(a.input);
	cv::VideoCapture video;
	cv::Mat frame;
	double fps = 30.0;
	if (still) {
		frame = cv::imread(a.input, cv::IMREAD_COLOR);
		if (frame.empty())
			die("'" + a.input + "': cannot read the image (missing, empty or corrupt)");
	} else {
		if (!video.open(a.input) || !video.read(frame) || frame.empty())
			die("'" + a.input + "': cannot read the video (missing, empty, corrupt or an unknown format)");
		fps = video.get(cv::CAP_PROP_FPS);
		if (!(fps > 0.0 && fps < 1000.0))
			fps = 30.0;
	}
	// Photos: faces of any size anywhere; video: the firmware's tracking settings.
	auto detector = openFaceDetector(a.detector, still ? DetectorUse::Photo : DetectorUse::Call);
	if (!detector)
		die(detector.status().message());
	FaceTracker tracker(**detector, **estimator);
	const fit::FitSettings settings = still ? fit::FitSettings::photo() : fit::FitSettings {};
	fit::FaceFitter fitter;
	if (Status s = fitter.configure(*model, settings, frame.cols, frame.rows); !s)
		die(s.message());
	fit::PosedFace posed;
	if (Status s = posed.configure(*model); !s)
		die(s.message());
	render::Rasterizer rasterizer;
	if (Status s = rasterizer.configure(frame.cols, frame.rows); !s)
		die(s.message());
	render::GBuffer gbuffer;
	gbuffer.resize(frame.cols, frame.rows);

	std::ofstream csv(a.out);
	if (!csv)
		die("cannot write '" + a.out + "'");
	csv << "time_s,face,yaw_deg,pitch_deg,roll_deg,tx_cm,ty_cm,tz_cm,focal_px";
	for (const std::string &name : model->expressionNames)
		csv << ',' << name;
	csv << ",reprojection_px\n";

	cv::VideoWriter writer;
	int frames = 0, fitted = 0;
	double errorSum = 0.0;
	for (;;) {
		if (frame.cols != fitter.width() || frame.rows != fitter.height())
			die("'" + a.input + "' frame " + std::to_string(frames) + " is " + std::to_string(frame.cols) + "x" +
			    std::to_string(frame.rows) + ", the first was " + std::to_string(fitter.width()) + "x" +
			    std::to_string(fitter.height()));
		const ImageView view = packedView(frame.data, PixelFormat::Bgr888, frame.cols, frame.rows);
		FaceResult face;
		if (still)
			tracker.locate(view, face);
		else
			tracker.process(view, static_cast<std::int64_t>(frames * 1e9 / fps), face);
		fit::FitResult r;
		const bool ok = face.found && fitter.fit(face.landmarks, r);
		char buf[160];
		std::snprintf(buf, sizeof buf, "%.4f,%d", frames / fps, ok ? 1 : 0);
		csv << buf;
		if (ok) {
			std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f", r.yawDeg, r.pitchDeg, r.rollDeg,
				      r.translation.x(), r.translation.y(), r.translation.z(), r.focalPx);
			csv << buf;
			for (int j = 0; j < fit::kNumExpressions; ++j) {
				std::snprintf(buf, sizeof buf, ",%.4f", r.expression(j));
				csv << buf;
			}
			std::snprintf(buf, sizeof buf, ",%.3f\n", r.meanErrorPx);
			csv << buf;
			++fitted;
			errorSum += r.meanErrorPx;
		} else {
			csv << std::string(7 + fit::kNumExpressions + 1, ',') << '\n';
		}
		if (!a.draw.empty()) {
			if (ok) {
				posed.pose(fitter.identity(), r.expression, r);
				drawFit(frame, posed, r, face, rasterizer, gbuffer);
			}
			if (still) {
				if (!cv::imwrite(a.draw, frame))
					die("cannot write the overlay '" + a.draw + "'");
			} else {
				if (!writer.isOpened() &&
				    !writer.open(a.draw, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, frame.size()))
					die("cannot write the overlay video '" + a.draw + "'");
				writer.write(frame);
			}
		}
		++frames;
		if (still || frames == a.maxFrames || !video.read(frame) || frame.empty())
			break;
	}
	csv.flush();
	if (!csv)
		die("writing '" + a.out + "' failed");
	std::fprintf(stderr, "moodcam-track: %d frames, %d fitted, mean reprojection %.2f px\n", frames, fitted,
		     fitted ? errorSum / fitted : 0.0);
	return 0;
}
