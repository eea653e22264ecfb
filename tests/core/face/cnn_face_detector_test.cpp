// The CNN face detector on real photos (recall and false positives beside the LBP cascade), framed
// as 1280×720 calls, with a search region, int8 against float, every kernel path identical, against
// upstream face-api's own boxes, and refusing bad model files by name.
#include "core/base/color_convert.hpp"
#include "core/face/cnn_face_detector.hpp"
#include "core/face/face_tracker.hpp"
#include "core/face/landmark_estimator.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cascade_face_detector.hpp"
#include "tests/support/alloc_counter.hpp"
#include "tests/support/face_photos.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace moodcam {
namespace {

const char *kCascadePath = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";

std::string modelPath() { return MOODCAM_MODEL_DIR "/detector.mcm"; }

// Every face of the test photos: upstream face-api 1.7.15's SSD MobileNet v1 (the stronger of its
// detectors, minConfidence 0.5) through tools/eval/faceapi.mjs, boxes [x, y, w, h] in pixels. All
// of them are taller than 1/8 of their photo.
struct Photo {
	const char *path;
	std::vector<FaceBox> faces;
};

const std::vector<Photo> &photos()
{
	static const std::vector<Photo> p {
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample1.jpg",
		  { { 413.96f, 355.38f, 177.64f, 238.37f },
		    { 838.12f, 420.82f, 186.93f, 227.47f },
		    { 1475.81f, 199.76f, 203.3f, 240.53f } } },
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample2.jpg",
		  { { 1447.11f, 153.07f, 193.16f, 242.8f },
		    { 901.37f, 218.09f, 151.24f, 234.75f },
		    { 360.92f, 126.64f, 152.68f, 258.35f } } },
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample3.jpg",
		  { { 585.23f, 329.2f, 199.15f, 271.23f },
		    { 1514.3f, 292.26f, 169.75f, 279.09f },
		    { 1074.99f, 214.7f, 220.54f, 299.13f } } },
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample4.jpg",
		  { { 664.22f, 52.25f, 187.17f, 258.29f },
		    { 257.2f, 184.42f, 162.06f, 245.81f },
		    { 988.41f, 179.82f, 169.15f, 227.56f },
		    { 1276.9f, 144.14f, 145.4f, 242.54f } } },
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample5.jpg",
		  { { 787.4f, 108.7f, 156.01f, 212.06f },
		    { 1112.37f, 197.73f, 159.34f, 236.78f },
		    { 1406.43f, 390.03f, 165.76f, 270.15f },
		    { 597.5f, 414.98f, 166.65f, 248.59f },
		    { 376.82f, 859.23f, 171.93f, 300.37f } } },
		{ MOODCAM_ASSET_DIR "/face-api/demo/sample6.jpg",
		  { { 680.68f, 321.36f, 159.41f, 306.4f },
		    { 1180.63f, 304.81f, 188.0f, 280.08f },
		    { 1487.24f, 263.13f, 211.95f, 294.44f },
		    { 249.53f, 467.3f, 210.16f, 290.94f } } },
		{ MOODCAM_SOURCE_DIR "/../shared/faces/obama.jpg", { { 373.94f, 109.46f, 227.58f, 309.19f } } },
		{ MOODCAM_SOURCE_DIR "/../shared/faces/biden.jpg", { { 441.52f, 155.01f, 261.07f, 395.13f } } },
	};
	return p;
}

// A detection matches a face when each box holds the other's centre.
bool holdsCentre(const FaceBox &outer, const FaceBox &inner)
{
	const float cx = inner.x + 0.5f * inner.w, cy = inner.y + 0.5f * inner.h;
	return cx >= outer.x && cx <= outer.x + outer.w && cy >= outer.y && cy <= outer.y + outer.h;
}
bool matches(const FaceBox &a, const FaceBox &b) { return holdsCentre(a, b) && holdsCentre(b, a); }

float iou(const FaceBox &a, const FaceBox &b)
{
	const float w = std::max(0.0f, std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x));
	const float h = std::max(0.0f, std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y));
	return w * h / (a.area() + b.area() - w * h);
}

struct Score {
	int found = 0, truth = 0, falsePositives = 0;
};

Score score(const std::vector<FaceBox> &truth, const FaceBox *boxes, int n)
{
	Score s;
	s.truth = static_cast<int>(truth.size());
	for (const FaceBox &t : truth)
		for (int i = 0; i < n; ++i)
			if (matches(t, boxes[i])) {
				++s.found;
				break;
			}
	for (int i = 0; i < n; ++i) {
		bool any = false;
		for (const FaceBox &t : truth)
			any = any || matches(t, boxes[i]);
		s.falsePositives += !any;
	}
	return s;
}

ImageView viewOf(const cv::Mat &m) { return packedView(m.data, PixelFormat::Bgr888, m.cols, m.rows); }

std::string baseName(const std::string &p) { return p.substr(p.rfind('/') + 1); }

class CnnFaceDetectorTest : public ::testing::Test
{
protected:
	void SetUp() override
	{
		std::error_code ec;
		if (!std::filesystem::exists(modelPath(), ec))
			GTEST_SKIP() << "no converted model at " << modelPath() << " (the native build makes it)";
		for (const Photo &p : photos())
			if (!std::filesystem::exists(p.path, ec))
				GTEST_SKIP() << "no test photo " << p.path << " (tools/setup.sh fetches the demo photos)";
	}

	static std::unique_ptr<CnnFaceDetector> open(CnnFaceDetectorSettings s = {})
	{
		auto d = CnnFaceDetector::open(modelPath(), s);
		EXPECT_TRUE(d) << d.status().message();
		return d ? std::move(*d) : nullptr;
	}

	static cv::Mat image(const Photo &p)
	{
		cv::Mat m = cv::imread(p.path, cv::IMREAD_COLOR);
		EXPECT_FALSE(m.empty()) << p.path;
		return m;
	}
};

TEST_F(CnnFaceDetectorTest, FindsEveryLargeFaceOfTheRealPhotos)
{
	// The shipped threshold: face-api's own 0.5 misses three of these 24 faces, as upstream does (two
	// turned faces of sample2, one of sample4).
	auto cnn = open();
	ASSERT_TRUE(cnn);
	// The cascade as the photo tools run it, searching faces down to 1/8 of the height.
	auto cascade = CascadeFaceDetector::open(kCascadePath, CascadeSettings { 0.1f, 0.3f, 1.1, 4 });
	Score cnnTotal, cascadeTotal;
	for (const Photo &p : photos()) {
		const cv::Mat img = image(p);
		FaceBox boxes[32];
		float scores[32];
		const int n = cnn->detectScored(viewOf(img), nullptr, boxes, scores, 32);
		const Score s = score(p.faces, boxes, n);
		Score c;
		if (cascade) {
			FaceBox cb[32];
			c = score(p.faces, cb, (*cascade)->detect(viewOf(img), nullptr, cb, 32));
		}
		std::printf("  %-12s cnn: %d/%d faces, %d false positives | lbp cascade: %d/%d faces, %d false positives\n",
			    baseName(p.path).c_str(), s.found, s.truth, s.falsePositives, c.found, c.truth, c.falsePositives);
		for (int i = 0; i < n; ++i)
			std::printf("    cnn box (%.0f, %.0f) %.0f×%.0f score %.2f\n", boxes[i].x, boxes[i].y, boxes[i].w, boxes[i].h,
				    scores[i]);
		EXPECT_EQ(s.found, s.truth) << p.path;
		for (int i = 1; i < n; ++i)
			EXPECT_GE(boxes[i - 1].area(), boxes[i].area()) << "largest first";
		for (int i = 0; i < n; ++i)
			EXPECT_TRUE(scores[i] > cnn->settings().scoreThreshold && scores[i] <= 1.0f);
		cnnTotal.found += s.found, cnnTotal.truth += s.truth, cnnTotal.falsePositives += s.falsePositives;
		cascadeTotal.found += c.found, cascadeTotal.truth += c.truth, cascadeTotal.falsePositives += c.falsePositives;
	}
	std::printf("recall: cnn %d/%d (%d false positives), lbp cascade %d/%d (%d false positives)\n", cnnTotal.found, cnnTotal.truth,
		    cnnTotal.falsePositives, cascadeTotal.found, cascadeTotal.truth, cascadeTotal.falsePositives);
	EXPECT_LE(cnnTotal.falsePositives, 2);
}

// A 1280×720 call frame of the photo scaled so the face is `fraction` of the frame high, the face
// centred at (640, 330); where the photo ends, its edge pixels repeat.
cv::Mat callFrame(const cv::Mat &img, const FaceBox &face, double fraction, FaceBox &faceInFrame)
{
	const double s = 720.0 * fraction / face.h;
	cv::Mat scaled;
	cv::resize(img, scaled, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
	const double cx = (face.x + 0.5 * face.w) * s, cy = (face.y + 0.5 * face.h) * s;
	const int left = static_cast<int>(std::lround(cx - 640.0)), top = static_cast<int>(std::lround(cy - 330.0));
	cv::Mat frame;
	cv::copyMakeBorder(scaled, frame, std::max(0, -top), std::max(0, top + 720 - scaled.rows), std::max(0, -left),
			   std::max(0, left + 1280 - scaled.cols), cv::BORDER_REPLICATE);
	frame = frame(cv::Rect(std::max(0, left), std::max(0, top), 1280, 720)).clone();
	faceInFrame = { static_cast<float>(face.x * s - left), static_cast<float>(face.y * s - top), static_cast<float>(face.w * s),
			static_cast<float>(face.h * s) };
	return frame;
}

// A third of the frame high: the default input size. An eighth (90 px): input size 640.
struct CallCase {
	double fraction;
	int inputSize;
};
class CnnFaceDetectorCallTest : public CnnFaceDetectorTest, public ::testing::WithParamInterface<CallCase>
{};

TEST_P(CnnFaceDetectorCallTest, FindsTheFaceOfA720pCall)
{
	CnnFaceDetectorSettings settings;
	settings.inputSize = GetParam().inputSize;
	auto cnn = open(settings);
	ASSERT_TRUE(cnn);
	auto cascade = CascadeFaceDetector::open(kCascadePath);
	int cnnFound = 0, cascadeFound = 0, calls = 0, cnnFalse = 0, cascadeFalse = 0;
	for (const Photo &p : photos()) {
		const cv::Mat img = image(p);
		for (const FaceBox &face : p.faces)
			for (double fraction : { GetParam().fraction }) {
				FaceBox truth;
				const cv::Mat frame = callFrame(img, face, fraction, truth);
				FaceBox boxes[16];
				const int n = cnn->detect(viewOf(frame), nullptr, boxes, 16);
				bool found = false;
				for (int i = 0; i < n; ++i)
					found = found || matches(truth, boxes[i]);
				// The other people of the photo may be in the frame too: count only boxes far from every face.
				const Score s = score({ truth }, boxes, n);
				cnnFound += found;
				cnnFalse += s.falsePositives;
				if (cascade) {
					FaceBox cb[16];
					const int cn = (*cascade)->detect(viewOf(frame), nullptr, cb, 16);
					const Score c = score({ truth }, cb, cn);
					cascadeFound += c.found;
					cascadeFalse += c.falsePositives;
				}
				++calls;
				if (GetParam().fraction > 0.2) {
					EXPECT_TRUE(found) << baseName(p.path) << " face at (" << face.x << ", " << face.y << "), 1/"
							   << std::lround(1.0 / fraction) << " of the frame high";
				}
			}
	}
	// At an eighth, sample2's face turned away on the left (upstream SSD score 0.76) stays below
	// the threshold at every input size; all others are found.
	if (GetParam().fraction < 0.2) {
		EXPECT_GE(cnnFound, calls - 1);
	}
	std::printf("720p calls, face 1/%ld of the height: cnn (input %d) found %d/%d (%d boxes elsewhere, other people of the photo "
		    "included), lbp cascade found %d/%d (%d boxes elsewhere)\n",
		    std::lround(1.0 / GetParam().fraction), GetParam().inputSize, cnnFound, calls, cnnFalse, cascadeFound, calls,
		    cascadeFalse);
}

INSTANTIATE_TEST_SUITE_P(Framings, CnnFaceDetectorCallTest, ::testing::Values(CallCase { 1.0 / 3.0, 416 }, CallCase { 1.0 / 8.0, 640 }),
			 [](const auto &info) {
				 return std::string(info.param.fraction < 0.2 ? "eighth" : "third") + "_input" +
					std::to_string(info.param.inputSize);
			 });

// Pictures without a face: each test photo with every face and its hair covered by the photo's
// own mean colour, and the patterns a camera shows when nothing is in front of it.
std::vector<cv::Mat> faceFreePictures()
{
	std::vector<cv::Mat> out;
	for (const Photo &p : photos()) {
		cv::Mat img = cv::imread(p.path, cv::IMREAD_COLOR);
		const cv::Scalar mean = cv::mean(img);
		for (const FaceBox &f : p.faces)
			cv::rectangle(img,
				      cv::Rect(cv::Point(static_cast<int>(f.x - 0.35f * f.w), static_cast<int>(f.y - 0.45f * f.h)),
					       cv::Size(static_cast<int>(1.7f * f.w), static_cast<int>(1.8f * f.h))),
				      mean, cv::FILLED);
		out.push_back(img);
	}
	cv::Mat bars(720, 1280, CV_8UC3);
	const cv::Scalar colours[] = { { 255, 255, 255 }, { 0, 255, 255 }, { 255, 255, 0 }, { 0, 255, 0 },
				       { 255, 0, 255 },	  { 0, 0, 255 },   { 255, 0, 0 },   { 0, 0, 0 } };
	for (int i = 0; i < 8; ++i)
		bars(cv::Rect(i * 160, 0, 160, 720)).setTo(colours[i]);
	out.push_back(bars);
	cv::Mat gradient(720, 1280, CV_8UC3);
	for (int y = 0; y < 720; ++y)
		gradient.row(y).setTo(cv::Scalar::all(y * 255 / 719));
	out.push_back(gradient);
	cv::Mat noise(720, 1280, CV_8UC3);
	cv::randu(noise, 0, 255);
	out.push_back(noise);
	return out;
}

// The shipped threshold is below face-api's 0.5, and what that lets in is turned down by the
// tracker: the landmark network draws a face in any square, and its shape's plausibility says
// whether one is there.
TEST_F(CnnFaceDetectorTest, FindsNoFaceWhereThereIsNone)
{
	auto cnn = open();
	ASSERT_TRUE(cnn);
	auto model = nn::ModelFile::readFile(test::landmarkModelPath());
	ASSERT_TRUE(model) << model.status().message();
	auto estimator = LandmarkEstimator::load(*model);
	ASSERT_TRUE(estimator) << estimator.status().message();
	int boxesFound = 0, pictures = 0;
	for (const cv::Mat &img : faceFreePictures()) {
		FaceBox boxes[16];
		float scores[16];
		const int n = cnn->detectScored(viewOf(img), nullptr, boxes, scores, 16);
		for (int i = 0; i < n; ++i)
			std::printf("  face-free picture %d: box (%.0f, %.0f) %.0f×%.0f score %.2f\n", pictures, boxes[i].x, boxes[i].y,
				    boxes[i].w, boxes[i].h, scores[i]);
		boxesFound += n;
		FaceTracker tracker(*cnn, **estimator);
		FaceResult r;
		int tracked = 0;
		for (int f = 0; f < 30; ++f) {
			tracker.process(viewOf(img), f * 33'333'333LL, r);
			tracked += r.found;
		}
		EXPECT_EQ(tracked, 0) << "face-free picture " << pictures << ": a face tracked on " << tracked << " of 30 frames";
		++pictures;
	}
	std::printf("%d boxes on %d face-free pictures at score threshold %.2f\n", boxesFound, pictures, cnn->settings().scoreThreshold);
	EXPECT_LE(boxesFound, 2);
}

TEST_F(CnnFaceDetectorTest, SearchesOnlyTheRegionOfInterest)
{
	auto cnn = open();
	ASSERT_TRUE(cnn);
	const Photo &p = photos()[0];
	const cv::Mat img = image(p);
	for (const FaceBox &face : p.faces) {
		// A tracker-sized region around one face: that face, in frame pixels.
		const FaceBox roi { face.x - face.w, face.y - face.h * 0.75f, face.w * 3.0f, face.h * 2.5f };
		FaceBox boxes[8];
		float scores[8];
		const int n = cnn->detectScored(viewOf(img), &roi, boxes, scores, 8);
		ASSERT_GE(n, 1);
		EXPECT_TRUE(matches(face, boxes[0])) << "box (" << boxes[0].x << ", " << boxes[0].y << ")";
		for (int i = 0; i < n; ++i) {
			EXPECT_GE(boxes[i].x, std::floor(roi.x) - 1.0f);
			EXPECT_LE(boxes[i].x + boxes[i].w, std::ceil(roi.x + roi.w) + 1.0f);
		}
	}
	// Sky and wall between the faces: nothing; a region outside the frame: nothing.
	const FaceBox empty { 0.0f, 0.0f, 300.0f, 300.0f };
	FaceBox boxes[8];
	EXPECT_EQ(cnn->detect(viewOf(img), &empty, boxes, 8), 0);
	const FaceBox outside { 5000.0f, 5000.0f, 100.0f, 100.0f };
	EXPECT_EQ(cnn->detect(viewOf(img), &outside, boxes, 8), 0);
}

TEST_F(CnnFaceDetectorTest, Int8BoxesStayCloseToTheFloatNetwork)
{
	CnnFaceDetectorSettings fs;
	fs.float32 = true;
	auto f32 = open(fs);
	auto s8 = open();
	ASSERT_TRUE(f32 && s8);
	double worst = 1.0;
	for (const Photo &p : photos()) {
		const cv::Mat img = image(p);
		FaceBox a[32], b[32];
		float sa[32], sb[32];
		const int na = f32->detectScored(viewOf(img), nullptr, a, sa, 32);
		const int nb = s8->detectScored(viewOf(img), nullptr, b, sb, 32);
		// Every float face that is clearly above the threshold has an int8 twin, and vice versa.
		for (int i = 0; i < na; ++i) {
			float best = 0.0f;
			for (int j = 0; j < nb; ++j)
				best = std::max(best, iou(a[i], b[j]));
			if (sa[i] > 0.6f) {
				EXPECT_GT(best, 0.85f) << baseName(p.path) << " float box " << i;
				worst = std::min(worst, static_cast<double>(best));
			}
		}
		std::printf("  %-12s float %d boxes, int8 %d boxes\n", baseName(p.path).c_str(), na, nb);
	}
	std::printf("worst IoU int8 vs float (faces scoring > 0.6): %.3f\n", worst);
}

TEST_F(CnnFaceDetectorTest, EveryKernelPathIsBitExactOnRealPhotos)
{
	CnnFaceDetectorSettings rs;
	rs.kernels = &nn::referenceKernels();
	auto ref = open(rs);
	ASSERT_TRUE(ref);
	for (const nn::KernelSet *k : { nn::avx2Kernels(), nn::neonKernels() }) {
		if (!k)
			continue;
		CnnFaceDetectorSettings ks;
		ks.kernels = k;
		auto fast = open(ks);
		ASSERT_TRUE(fast);
		for (const Photo &p : photos()) {
			const cv::Mat img = image(p);
			FaceBox a[32], b[32];
			float sa[32], sb[32];
			const int na = ref->detectScored(viewOf(img), nullptr, a, sa, 32);
			const int nb = fast->detectScored(viewOf(img), nullptr, b, sb, 32);
			ASSERT_EQ(na, nb) << k->name << " " << p.path;
			for (int i = 0; i < na; ++i) {
				EXPECT_EQ(a[i].x, b[i].x);
				EXPECT_EQ(a[i].y, b[i].y);
				EXPECT_EQ(a[i].w, b[i].w);
				EXPECT_EQ(a[i].h, b[i].h);
				EXPECT_EQ(sa[i], sb[i]);
			}
		}
	}
}

TEST_F(CnnFaceDetectorTest, AgreesWithUpstreamFaceApi)
{
	// Upstream TinyFaceDetector (inputSize 416, scoreThreshold 0.5) through tools/eval/faceapi.mjs.
	struct Upstream {
		int photo;
		FaceBox box;
	};
	const Upstream upstream[] = {
		{ 0, { 776.25f, 445.07f, 312.71f, 255.97f } },	{ 0, { 1421.82f, 215.14f, 307.29f, 283.23f } },
		{ 0, { 335.87f, 395.75f, 306.27f, 252.74f } },	{ 1, { 1403.46f, 173.9f, 276.4f, 263.19f } },
		{ 2, { 1005.26f, 252.17f, 323.93f, 275.24f } }, { 2, { 525.15f, 369.68f, 314.12f, 271.49f } },
		{ 2, { 1444.79f, 341.62f, 289.73f, 270.47f } }, { 3, { 624.93f, 98.47f, 253.23f, 229.04f } },
		{ 3, { 224.94f, 234.52f, 274.46f, 242.98f } },	{ 3, { 924.53f, 225.51f, 266.88f, 230.42f } },
		{ 4, { 313.99f, 897.1f, 315.44f, 311.1f } },	{ 4, { 1346.4f, 418.29f, 303.98f, 282.02f } },
		{ 4, { 534.17f, 436.03f, 284.94f, 240.49f } },	{ 4, { 1057.84f, 241.85f, 279.27f, 247.99f } },
		{ 4, { 735.12f, 133.71f, 236.13f, 195.4f } },	{ 5, { 1432.1f, 313.66f, 298.42f, 290.1f } },
		{ 5, { 615.55f, 377.55f, 295.3f, 275.88f } },	{ 5, { 1092.1f, 360.43f, 295.32f, 275.38f } },
		{ 5, { 186.8f, 517.77f, 335.19f, 289.2f } },	{ 6, { 334.28f, 141.64f, 309.48f, 309.42f } },
		{ 7, { 339.38f, 225.56f, 440.2f, 383.68f } },
	};
	CnnFaceDetectorSettings s;
	s.inputSize = 416;
	s.scoreThreshold = 0.3f; // a face upstream scores just above 0.5 may land just below here
	s.float32 = true;
	auto f32 = open(s);
	ASSERT_TRUE(f32);
	double sum = 0.0, worst = 1.0;
	for (const Upstream &u : upstream) {
		const cv::Mat img = image(photos()[u.photo]);
		FaceBox boxes[32];
		const int n = f32->detect(viewOf(img), nullptr, boxes, 32);
		float best = 0.0f;
		for (int i = 0; i < n; ++i)
			best = std::max(best, iou(u.box, boxes[i]));
		sum += best;
		worst = std::min(worst, static_cast<double>(best));
		EXPECT_GT(best, 0.8f) << baseName(photos()[u.photo].path) << " upstream box (" << u.box.x << ", " << u.box.y << ")";
	}
	std::printf("float net vs upstream face-api boxes: mean IoU %.3f, worst %.3f over %zu faces\n", sum / std::size(upstream), worst,
		    std::size(upstream));
}

TEST_F(CnnFaceDetectorTest, SameFacesFromEveryPixelFormat)
{
	auto cnn = open();
	ASSERT_TRUE(cnn);
	const cv::Mat bgr = image(photos()[6]);
	cv::Mat rgb;
	cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
	FaceBox a[4], b[4];
	const int na = cnn->detect(viewOf(bgr), nullptr, a, 4);
	const int nb = cnn->detect(packedView(rgb.data, PixelFormat::Rgb888, rgb.cols, rgb.rows), nullptr, b, 4);
	ASSERT_EQ(na, 1);
	ASSERT_EQ(nb, 1);
	EXPECT_EQ(a[0].x, b[0].x);
	EXPECT_EQ(a[0].w, b[0].w);
	// YUYV (4:2:2, limited range) through the generic pixel access: the same face, nearly the same box.
	cv::Mat even = bgr(cv::Rect(0, 0, bgr.cols & ~1, bgr.rows & ~1)).clone();
	std::vector<std::uint8_t> yuyv(imageBytes(PixelFormat::Yuyv, even.cols, even.rows));
	const ImageView yv = packedView(yuyv.data(), PixelFormat::Yuyv, even.cols, even.rows);
	ASSERT_TRUE(convertImage(viewOf(even), yv));
	FaceBox c[4];
	ASSERT_EQ(cnn->detect(yv, nullptr, c, 4), 1);
	EXPECT_GT(iou(a[0], c[0]), 0.9f);
}

TEST_F(CnnFaceDetectorTest, DetectAllocatesNothing)
{
	auto cnn = open();
	ASSERT_TRUE(cnn);
	const cv::Mat img = image(photos()[0]);
	FaceBox boxes[8];
	float scores[8];
	const FaceBox roi { 300.0f, 300.0f, 500.0f, 400.0f };
	(void)cnn->detectScored(viewOf(img), nullptr, boxes, scores, 8);
	const long before = test::allocationCount();
	for (int i = 0; i < 3; ++i) {
		(void)cnn->detectScored(viewOf(img), nullptr, boxes, scores, 8);
		(void)cnn->detect(viewOf(img), &roi, boxes, 8);
	}
	EXPECT_EQ(test::allocationCount() - before, 0);
}

TEST_F(CnnFaceDetectorTest, RefusesBadModelFilesByName)
{
	auto missing = CnnFaceDetector::open("/nonexistent/detector.mcm");
	ASSERT_FALSE(missing);
	EXPECT_NE(missing.status().message().find("/nonexistent/detector.mcm"), std::string::npos) << missing.status().message();

	// Another model (the landmark net's) is named as not a face detector.
	const std::string other = MOODCAM_MODEL_DIR "/landmarks.mcm";
	std::error_code ec;
	if (std::filesystem::exists(other, ec)) {
		auto wrong = CnnFaceDetector::open(other);
		ASSERT_FALSE(wrong);
		EXPECT_NE(wrong.status().message().find(other), std::string::npos) << wrong.status().message();
		EXPECT_NE(wrong.status().message().find("not a face detector"), std::string::npos) << wrong.status().message();
	}

	// A flipped payload byte and a truncation: refused, naming the file.
	std::ifstream in(modelPath(), std::ios::binary);
	std::vector<char> bytes { std::istreambuf_iterator<char>(in), {} };
	const std::string dir = std::filesystem::temp_directory_path() /
				("cnn_detector_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
	std::filesystem::create_directories(dir);
	const std::string corrupt = dir + "/corrupt.mcm", truncated = dir + "/truncated.mcm";
	bytes[bytes.size() / 2] ^= 0x40;
	std::ofstream(corrupt, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
	std::ofstream(truncated, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 3));
	for (const std::string &path : { corrupt, truncated }) {
		auto r = CnnFaceDetector::open(path);
		ASSERT_FALSE(r) << path;
		EXPECT_NE(r.status().message().find(path), std::string::npos) << r.status().message();
	}
	std::filesystem::remove_all(dir);

	CnnFaceDetectorSettings bad;
	bad.inputSize = 100;
	EXPECT_FALSE(CnnFaceDetector::open(modelPath(), bad));
}

} // namespace
} // namespace moodcam
