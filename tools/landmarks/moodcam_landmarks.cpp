// moodcam-landmarks IMAGE...: one JSON line per image with the face box, 68 landmarks and a
// confidence (input pixels), "face": false when there is none; --draw OUT.png writes an overlay.
#include "core/face/face_tracker.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/face_detectors.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using namespace moodcam;

namespace {

constexpr const char *kInstalledModel = "/usr/share/moodcam/models/landmarks.mcm";

struct Args {
	std::vector<std::string> images;
	std::string draw;
	std::string model;
	std::string detector = MOODCAM_DEFAULT_DETECTOR;
};

int usage(FILE *to)
{
	std::fprintf(to, "usage: moodcam-landmarks [--model FILE.mcm] [--detector DETECTOR.mcm|CASCADE.xml] [--draw OUT.png] IMAGE...\n"
			 "Prints one JSON line per image: {\"image\", \"face\", \"box\", \"landmarks\", \"confidence\"}.\n"
			 "With several images, --draw writes OUT-1.png, OUT-2.png, ...\n");
	return to == stdout ? 0 : 2;
}

std::string jsonString(const std::string &s)
{
	std::string o = "\"";
	for (unsigned char c : s) {
		if (c == '"' || c == '\\')
			o += '\\', o += static_cast<char>(c);
		else if (c < 0x20) {
			char buf[8];
			std::snprintf(buf, sizeof buf, "\\u%04x", c);
			o += buf;
		} else
			o += static_cast<char>(c);
	}
	return o + "\"";
}

std::string drawPath(const std::string &base, std::size_t index, std::size_t count)
{
	if (count == 1)
		return base;
	const std::filesystem::path p(base);
	return (p.parent_path() / (p.stem().string() + "-" + std::to_string(index + 1) + p.extension().string())).string();
}

void drawOverlay(cv::Mat &img, const FaceResult &face)
{
	const float scale = std::max(1.0f, face.box.w / 150.0f);
	const int r = static_cast<int>(std::lround(1.5f * scale)), t = std::max(1, static_cast<int>(scale));
	cv::rectangle(img, cv::Rect2f(face.box.x, face.box.y, face.box.w, face.box.h), cv::Scalar(255, 160, 0), t);
	// Connect the iBUG-68 contours: jaw, brows, nose bridge, nostrils, eyes, lips.
	const int runs[][3] = { { 0, 16, 0 },  { 17, 21, 0 }, { 22, 26, 0 }, { 27, 30, 0 }, { 31, 35, 0 },
				{ 36, 41, 1 }, { 42, 47, 1 }, { 48, 59, 1 }, { 60, 67, 1 } };
	for (const auto &run : runs) {
		for (int i = run[0]; i < run[1]; ++i)
			cv::line(img, { static_cast<int>(face.landmarks[i].x), static_cast<int>(face.landmarks[i].y) },
				 { static_cast<int>(face.landmarks[i + 1].x), static_cast<int>(face.landmarks[i + 1].y) },
				 cv::Scalar(0, 220, 255), t, cv::LINE_AA);
		if (run[2])
			cv::line(img, { static_cast<int>(face.landmarks[run[1]].x), static_cast<int>(face.landmarks[run[1]].y) },
				 { static_cast<int>(face.landmarks[run[0]].x), static_cast<int>(face.landmarks[run[0]].y) },
				 cv::Scalar(0, 220, 255), t, cv::LINE_AA);
	}
	for (const Point2f &p : face.landmarks)
		cv::circle(img, { static_cast<int>(p.x), static_cast<int>(p.y) }, r, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA);
}

} // namespace

int main(int argc, char **argv)
{
	Args a;
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		auto value = [&](std::string &to) {
			if (i + 1 >= argc) {
				std::fprintf(stderr, "moodcam-landmarks: error: %s needs a value\n", k.c_str());
				std::exit(2);
			}
			to = argv[++i];
		};
		if (k == "--help" || k == "-h")
			return usage(stdout);
		if (k == "--draw")
			value(a.draw);
		else if (k == "--model")
			value(a.model);
		else if (k == "--detector")
			value(a.detector);
		else if (k.size() > 1 && k[0] == '-') {
			std::fprintf(stderr, "moodcam-landmarks: error: unknown option '%s'\n", k.c_str());
			return usage(stderr);
		} else
			a.images.push_back(k);
	}
	if (a.images.empty())
		return usage(stderr);
	if (a.model.empty()) {
		std::error_code ec;
		a.model = std::filesystem::exists(MOODCAM_DEFAULT_MODEL, ec) ? MOODCAM_DEFAULT_MODEL : kInstalledModel;
	}

	auto model = nn::ModelFile::readFile(a.model);
	if (!model) {
		std::fprintf(stderr, "moodcam-landmarks: error: %s\n", model.status().message().c_str());
		return 1;
	}
	auto estimator = LandmarkEstimator::load(*model);
	if (!estimator) {
		std::fprintf(stderr, "moodcam-landmarks: error: %s\n", estimator.status().message().c_str());
		return 1;
	}
	auto detector = openFaceDetector(a.detector, DetectorUse::Photo);
	if (!detector) {
		std::fprintf(stderr, "moodcam-landmarks: error: %s\n", detector.status().message().c_str());
		return 1;
	}
	FaceTracker tracker(**detector, **estimator);

	int failures = 0;
	for (std::size_t n = 0; n < a.images.size(); ++n) {
		const std::string &path = a.images[n];
		cv::Mat img;
		try {
			img = cv::imread(path, cv::IMREAD_COLOR);
		} catch (const cv::Exception &) {
			img.release();
		}
		if (img.empty()) {
			std::fprintf(stderr,
				     "moodcam-landmarks: error: '%s': cannot read the image (missing, empty, corrupt or too large)\n",
				     path.c_str());
			std::printf("{\"image\": %s, \"face\": false, \"error\": \"cannot read the image\"}\n", jsonString(path).c_str());
			++failures;
			continue;
		}
		const ImageView view = packedView(img.data, PixelFormat::Bgr888, img.cols, img.rows);
		FaceResult face;
		tracker.locate(view, face);
		if (!face.found) {
			std::printf("{\"image\": %s, \"face\": false}\n", jsonString(path).c_str());
		} else {
			std::string line = "{\"image\": " + jsonString(path) + ", \"face\": true, \"box\": [";
			char buf[64];
			std::snprintf(buf, sizeof buf, "%.1f, %.1f, %.1f, %.1f], \"landmarks\": [", face.box.x, face.box.y, face.box.w,
				      face.box.h);
			line += buf;
			for (int i = 0; i < kNumLandmarks; ++i) {
				std::snprintf(buf, sizeof buf, "%s[%.2f, %.2f]", i ? ", " : "", face.landmarks[i].x, face.landmarks[i].y);
				line += buf;
			}
			std::snprintf(buf, sizeof buf, "], \"confidence\": %.3f}", face.confidence);
			line += buf;
			std::printf("%s\n", line.c_str());
		}
		if (!a.draw.empty()) {
			if (face.found)
				drawOverlay(img, face);
			const std::string out = drawPath(a.draw, n, a.images.size());
			bool ok = false;
			try {
				ok = cv::imwrite(out, img);
			} catch (const cv::Exception &) {
				ok = false;
			}
			if (!ok) {
				std::fprintf(stderr, "moodcam-landmarks: error: cannot write the overlay '%s'\n", out.c_str());
				++failures;
			}
		}
		std::fflush(stdout);
	}
	return failures ? 1 : 0;
}
