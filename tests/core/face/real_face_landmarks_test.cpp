// Our landmarks against upstream face-api's own pipeline (its detector, crop and float network, run
// in node by tools/eval/) on every face of the real test photos framed as a 1280×720 call:
// given upstream's box, and after 30 tracked frames of the photo held still.
#include "core/face/cnn_face_detector.hpp"
#include "core/face/face_crop.hpp"
#include "core/face/face_tracker.hpp"
#include "tests/support/face_photos.hpp"
#include "tools/synth/call_framing.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

namespace moodcam {
namespace {

constexpr const char *kList = MOODCAM_SOURCE_DIR "/tests/data/real_faces/photos.json";
// node tools/eval/faceapi.mjs --detector tiny on the frames moodcam-frame-faces writes.
constexpr const char *kUpstream = MOODCAM_SOURCE_DIR "/tests/data/real_faces/framed_upstream.jsonl";

struct UpstreamFace {
	FaceBox box;
	Landmarks landmarks {};
	bool found = false;
};

// The upstream face nearest the frame centre, per framed image name.
std::map<std::string, UpstreamFace> readUpstream(const char *path, float cx, float cy)
{
	std::map<std::string, UpstreamFace> faces;
	std::ifstream in(path);
	std::string line;
	while (std::getline(in, line)) {
		const auto j = nlohmann::json::parse(line, nullptr, false);
		if (!j.is_object() || !j.contains("faces"))
			continue;
		std::string name = j.value("image", "");
		name = name.substr(name.find_last_of('/') + 1);
		name = name.substr(0, name.find_last_of('.'));
		UpstreamFace best;
		float bestD = 1e30f;
		for (const auto &f : j["faces"]) {
			const auto &b = f["box"];
			const FaceBox box { b[0].get<float>(), b[1].get<float>(), b[2].get<float>(), b[3].get<float>() };
			const float d = std::hypot(box.x + 0.5f * box.w - cx, box.y + 0.5f * box.h - cy);
			if (d >= bestD)
				continue;
			bestD = d;
			best.box = box;
			best.found = true;
			for (int i = 0; i < kNumLandmarks; ++i)
				best.landmarks[i] = { f["landmarks"][i][0].get<float>(), f["landmarks"][i][1].get<float>() };
		}
		// The frame is centred on the face: upstream's nearest being far off means it missed this one.
		best.found = best.found && bestD < 100.0f;
		faces[name] = best;
	}
	return faces;
}

// Mean landmark distance as a share of upstream's inter-ocular distance.
float meanError(const Landmarks &ours, const Landmarks &ref)
{
	float sum = 0.0f;
	for (int i = 0; i < kNumLandmarks; ++i)
		sum += std::hypot(ours[i].x - ref[i].x, ours[i].y - ref[i].y);
	return sum / kNumLandmarks / interOcularDistance(ref);
}

// Upstream's detector, as a box it found: the tracker then frames and follows the face itself.
class FixedDetector final : public FaceDetector
{
public:
	int detect(const ImageView &, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept override
	{
		if (maxFaces < 1 || (roi && (box.x + 0.5f * box.w < roi->x || box.x + 0.5f * box.w > roi->x + roi->w)))
			return 0;
		faces[0] = box;
		return 1;
	}
	FaceBox box;
};

class RealFaceLandmarks : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (const std::string why = test::missingFaceAssets(); !why.empty())
			GTEST_SKIP() << why;
		photos_ = synth::readRealPhotos(kList, MOODCAM_ASSET_DIR, MOODCAM_SOURCE_DIR "/../shared");
		ASSERT_FALSE(photos_.empty()) << kList;
		upstream_ = readUpstream(kUpstream, 640.0f, 360.0f);
		ASSERT_FALSE(upstream_.empty()) << kUpstream;
		auto m = nn::ModelFile::readFile(test::landmarkModelPath());
		ASSERT_TRUE(m) << m.status().message();
		auto e = LandmarkEstimator::load(*m);
		ASSERT_TRUE(e) << e.status().message();
		estimator_ = std::move(*e);
	}

	// Every framed face that upstream finds, through a tracker on detectorFor(upstream face): mean
	// ≤ 3 %, worst ≤ 6 % of the eye distance on the first frame and after 30 tracked ones.
	template <typename DetectorFor> void compare(DetectorFor detectorFor);

	std::vector<synth::RealPhoto> photos_;
	std::map<std::string, UpstreamFace> upstream_;
	std::unique_ptr<LandmarkEstimator> estimator_;
};

// The framing face-api uses is what the network was trained on: given upstream's own box, our int8
// network sees the same crop and lands on the same points; held still, the track's own framing
// (the detector box derived from the landmarks) keeps them there.
// Our detector, then our own tracking: the whole front end as the box runs it.
TEST_F(RealFaceLandmarks, OurDetectorAndTrackMatchUpstream)
{
	auto detector = CnnFaceDetector::open(MOODCAM_MODEL_DIR "/detector.mcm");
	ASSERT_TRUE(detector) << detector.status().message();
	compare([&](const UpstreamFace &) -> FaceDetector & { return **detector; });
}

TEST_F(RealFaceLandmarks, MatchUpstreamOnItsBoxAndAfterThirtyTrackedFrames)
{
	FixedDetector fixed;
	compare([&](const UpstreamFace &u) -> FaceDetector & {
		fixed.box = u.box;
		return fixed;
	});
}

template <typename DetectorFor> void RealFaceLandmarks::compare(DetectorFor detectorFor)
{
	std::vector<float> first, tracked;
	int faces = 0;
	for (const auto &p : photos_) {
		if (p.path.find("/shared/") != std::string::npos && !std::filesystem::exists(p.path))
			GTEST_SKIP() << "no " << p.path << " (the shared folder beside the checkout)";
		const cv::Mat img = cv::imread(p.path, cv::IMREAD_COLOR);
		ASSERT_FALSE(img.empty()) << p.path;
		for (int k = 0; k < static_cast<int>(p.faces.size()); ++k) {
			const std::string name = synth::framedName(p.path, k);
			const auto it = upstream_.find(name);
			ASSERT_NE(it, upstream_.end()) << name << " is not in " << kUpstream;
			if (!it->second.found)
				continue; // upstream finds no face there: nothing to compare with
			const cv::Mat frame = synth::frameAsCall(img, p.faces[k].box, 1.0f / 3.0f, cv::Size(1280, 720));
			const ImageView view = test::viewOf(frame);
			FaceTracker tracker(detectorFor(it->second), *estimator_);
			FaceResult r;
			for (int f = 0; f <= 30; ++f) {
				tracker.process(view, f * 33'333'333LL, r);
				ASSERT_TRUE(r.found) << name << " frame " << f;
				ASSERT_EQ(r.state, f == 0 ? TrackState::Detected : TrackState::Tracked) << name << " frame " << f;
				if (f == 0)
					first.push_back(meanError(r.landmarks, it->second.landmarks));
			}
			tracked.push_back(meanError(r.landmarks, it->second.landmarks));
			std::printf("%-12s first frame %5.2f %%, tracked %5.2f %% of the eye distance\n", name.c_str(), 100 * first.back(),
				    100 * tracked.back());
			++faces;
		}
	}
	ASSERT_GE(faces, 20);
	for (const auto *e : { &first, &tracked }) {
		float mean = 0.0f;
		for (float v : *e)
			mean += v;
		mean /= static_cast<float>(e->size());
		const float worst = *std::max_element(e->begin(), e->end());
		std::printf("%s: mean %.2f %%, worst %.2f %% over %d faces\n", e == &first ? "first frame" : "tracked", 100 * mean,
			    100 * worst, faces);
		EXPECT_LE(mean, 0.03f);
		EXPECT_LE(worst, 0.06f);
	}
}

// Where a real face is lost and how soon it is back: each framed face held still for a second,
// then a second of something a call brings (a hand over the face, blur, the light going, a roll of
// the head, fast sideways motion, leaving the frame), then still again. Reported per case; the face
// must be found again within 0.5 s of the disturbance ending. Found means the same person: the demo
// photos hold others beside them, and a track that moved to one of them has lost the user.
TEST_F(RealFaceLandmarks, TheTrackerFindsTheFaceAgainWithinHalfASecond)
{
	auto detector = CnnFaceDetector::open(MOODCAM_MODEL_DIR "/detector.mcm");
	ASSERT_TRUE(detector) << detector.status().message();
	struct Disturbance {
		const char *name;
		void (*apply)(const cv::Mat &still, const cv::Rect &face, double t, cv::Mat &out); // t: 0..1 over the second
		double (*shiftX)(double t) = [](double) { return 0.0; }; // where the face is moved to
	};
	const Disturbance cases[] = {
		{ "hand over the face",
		  [](const cv::Mat &still, const cv::Rect &face, double, cv::Mat &out) {
			  still.copyTo(out);
			  const int pad = face.width / 5;
			  cv::rectangle(out, cv::Rect(face.x - pad, face.y - pad, face.width + 2 * pad, face.height + 2 * pad),
					cv::Scalar(96, 128, 176), cv::FILLED);
		  } },
		{ "blur (sigma 10)",
		  [](const cv::Mat &still, const cv::Rect &, double, cv::Mat &out) { cv::GaussianBlur(still, out, {}, 10.0); } },
		{ "the light going (x0.35)",
		  [](const cv::Mat &still, const cv::Rect &, double, cv::Mat &out) { still.convertTo(out, -1, 0.35, 0.0); } },
		{ "head roll up to 34 degrees",
		  [](const cv::Mat &still, const cv::Rect &face, double t, cv::Mat &out) {
			  const cv::Point2f c(face.x + 0.5f * face.width, face.y + 0.5f * face.height);
			  cv::warpAffine(still, out, cv::getRotationMatrix2D(c, 34.0 * std::sin(M_PI * t), 1.0), still.size());
		  } },
		{ "fast sideways motion (up to 94 px a frame)",
		  [](const cv::Mat &still, const cv::Rect &, double t, cv::Mat &out) {
			  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 150.0 * std::sin(2 * M_PI * 3 * t), 0, 1, 0);
			  cv::warpAffine(still, out, shift, still.size());
		  },
		  [](double t) { return 150.0 * std::sin(2 * M_PI * 3 * t); } },
		{ "leaving the frame and coming back",
		  [](const cv::Mat &still, const cv::Rect &, double t, cv::Mat &out) {
			  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, -900.0 * std::sin(M_PI * t), 0, 1, 0);
			  cv::warpAffine(still, out, shift, still.size());
		  },
		  [](double t) { return -900.0 * std::sin(M_PI * t); } },
	};
	constexpr int kFps = 30, kBackWithin = kFps / 2;
	int clips = 0;
	for (const auto &p : photos_) {
		// The first face upstream finds in each of the first four photos (three hold others beside).
		if (p.path.find("/shared/") != std::string::npos && !std::filesystem::exists(p.path))
			continue;
		const std::string name = synth::framedName(p.path, 0);
		if (!upstream_.count(name) || !upstream_[name].found)
			continue;
		const cv::Mat img = cv::imread(p.path, cv::IMREAD_COLOR);
		ASSERT_FALSE(img.empty()) << p.path;
		const cv::Mat still = synth::frameAsCall(img, p.faces[0].box, 1.0f / 3.0f, cv::Size(1280, 720));
		const FaceBox &b = upstream_[name].box;
		const cv::Rect face(static_cast<int>(b.x), static_cast<int>(b.y), static_cast<int>(b.w), static_cast<int>(b.h));
		for (const Disturbance &d : cases) {
			FaceTracker tracker(**detector, *estimator_);
			FaceResult r;
			cv::Mat frame;
			int lostBefore = 0, lostDuring = 0, lastLost = -1, foundAgain = -1;
			for (int f = 0; f < 3 * kFps; ++f) {
				const bool disturbed = f >= kFps && f < 2 * kFps;
				const double t = (f - kFps) / static_cast<double>(kFps);
				if (disturbed)
					d.apply(still, face, t, frame);
				else
					still.copyTo(frame);
				const float faceX = b.x + 0.5f * b.w + (disturbed ? static_cast<float>(d.shiftX(t)) : 0.0f);
				tracker.process(test::viewOf(frame), f * 33'333'333LL, r);
				// Found means this person: another face of the photo taken meanwhile counts as lost.
				Point2f c;
				for (const Point2f &pt : r.landmarks)
					c.x += pt.x / kNumLandmarks, c.y += pt.y / kNumLandmarks;
				const bool theirs = r.found && std::hypot(c.x - faceX, c.y - (b.y + 0.5f * b.h)) < 0.5f * b.w;
				if (!theirs) {
					lostBefore += f < kFps;
					lostDuring += f >= kFps && f < 2 * kFps;
					lastLost = f;
				} else if (f >= 2 * kFps && foundAgain < 0) {
					foundAgain = f;
				}
			}
			std::printf("%-12s %-42s lost %2d of 30 frames; back %s\n", name.c_str(), d.name, lostDuring,
				    lastLost < kFps ? "(never lost)" : (std::to_string(foundAgain - 2 * kFps) + " frames after").c_str());
			EXPECT_EQ(lostBefore, 0) << name << ": " << d.name;
			EXPECT_LT(lastLost, 2 * kFps + kBackWithin) << name << ": " << d.name << ": still lost at frame " << lastLost;
		}
		if (++clips == 4)
			break;
	}
	EXPECT_GE(clips, 3);
}

} // namespace
} // namespace moodcam
