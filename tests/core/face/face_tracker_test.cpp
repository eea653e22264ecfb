// The tracker on made-up video: a still or moving face is detected once and then followed; a
// face that leaves is dropped and found again; implausible shapes score low; tracking allocates
// nothing between detector re-checks.
#include "core/face/face_crop.hpp"
#include "core/face/face_tracker.hpp"
#include "tests/support/face_photos.hpp"

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

namespace moodcam {
namespace {

// Counts calls, forwards to the real cascade.
class CountingDetector final : public FaceDetector
{
public:
	explicit CountingDetector(FaceDetector &inner) : inner_(inner) {}
	int detect(const ImageView &f, const FaceBox *roi, FaceBox *faces, int max) noexcept override
	{
		(roi ? verifications : fullSearches) += 1;
		return inner_.detect(f, roi, faces, max);
	}
	int fullSearches = 0;
	int verifications = 0;

private:
	FaceDetector &inner_;
};

class FaceTrackerTest : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (const std::string why = test::missingFaceAssets(); !why.empty())
			GTEST_SKIP() << why;
		auto m = nn::ModelFile::readFile(test::landmarkModelPath());
		ASSERT_TRUE(m) << m.status().message();
		auto e = LandmarkEstimator::load(*m);
		ASSERT_TRUE(e) << e.status().message();
		estimator_ = std::move(*e);
		auto d = CascadeFaceDetector::open(test::kDetectorPath);
		ASSERT_TRUE(d) << d.status().message();
		cascade_ = std::move(*d);
		photo_ = cv::imread(MOODCAM_ASSET_DIR "/astronaut.png", cv::IMREAD_COLOR);
		ASSERT_FALSE(photo_.empty());
	}

	// A 640×480 call frame: the astronaut's head and shoulders, shifted right by dx pixels.
	cv::Mat callFrame(int dx) const
	{
		cv::Mat frame;
		cv::resize(photo_(cv::Rect(60, 0, 400, 300)), frame, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
		cv::Mat shifted(frame.size(), frame.type(), cv::Scalar(128, 128, 128));
		const int w = frame.cols - std::abs(dx);
		frame(cv::Rect(dx < 0 ? -dx : 0, 0, w, frame.rows)).copyTo(shifted(cv::Rect(dx > 0 ? dx : 0, 0, w, frame.rows)));
		return shifted;
	}

	static constexpr std::int64_t kFrameNs = 33'333'333;
	std::unique_ptr<LandmarkEstimator> estimator_;
	std::unique_ptr<CascadeFaceDetector> cascade_;
	cv::Mat photo_;
};

TEST_F(FaceTrackerTest, RealFaceIsPlausibleAndBrokenShapesAreNot)
{
	FaceTracker tracker(*cascade_, *estimator_);
	const cv::Mat frame = callFrame(0);
	FaceResult r;
	tracker.locate(test::viewOf(frame), r);
	ASSERT_TRUE(r.found);
	const FaceSquare sq = squareFromLandmarks(r.landmarks);
	EXPECT_GT(landmarkPlausibility(r.landmarks, sq), 0.9f);
	EXPECT_GT(r.confidence, 0.9f);

	Landmarks flipped = r.landmarks; // upside down
	for (Point2f &p : flipped)
		p.y = 2 * sq.y + sq.side - p.y;
	EXPECT_LT(landmarkPlausibility(flipped, sq), 0.2f);
	Landmarks swapped = r.landmarks; // chin and nose exchanged
	std::swap(swapped[ibug::kChin], swapped[ibug::kNoseTip]);
	EXPECT_LT(landmarkPlausibility(swapped, sq), 0.2f);
	Landmarks collapsed;
	collapsed.fill({ 320.0f, 240.0f });
	EXPECT_EQ(landmarkPlausibility(collapsed, sq), 0.0f);
	Landmarks tiny = r.landmarks; // a face a tenth the size of its square
	for (Point2f &p : tiny)
		p = { sq.x + (p.x - sq.x) * 0.1f, sq.y + (p.y - sq.y) * 0.1f };
	EXPECT_LT(landmarkPlausibility(tiny, sq), 0.2f);
}

TEST_F(FaceTrackerTest, DetectsOnceThenFollowsAMovingFace)
{
	CountingDetector detector(*cascade_);
	FaceTracker tracker(detector, *estimator_);
	FaceResult r;
	float firstNoseX = 0.0f;
	for (int i = 0; i < 40; ++i) {
		const cv::Mat frame = callFrame(3 * i - 60);
		tracker.process(test::viewOf(frame), i * kFrameNs, r);
		ASSERT_TRUE(r.found) << "frame " << i;
		EXPECT_EQ(r.state, i == 0 ? TrackState::Detected : TrackState::Tracked);
		if (i == 0)
			firstNoseX = r.landmarks[ibug::kNoseTip].x;
	}
	// One detection, then a confirming search of the frame every 10th tracked frame.
	EXPECT_EQ(tracker.detections(), 1);
	EXPECT_EQ(detector.fullSearches, 1 + 39 / FaceTrackerSettings {}.verifyEveryFrames);
	EXPECT_EQ(detector.verifications, 0);
	// 39 frames × 3 px to the right; the smoothing may trail by about a frame.
	EXPECT_NEAR(r.landmarks[ibug::kNoseTip].x - firstNoseX, 117.0f, 6.0f);
}

TEST_F(FaceTrackerTest, DropsAFaceThatLeavesAndFindsItAgain)
{
	CountingDetector detector(*cascade_);
	FaceTracker tracker(detector, *estimator_);
	FaceResult r;
	const cv::Mat face = callFrame(0);
	const cv::Mat empty(face.size(), face.type(), cv::Scalar(60, 90, 120));
	int i = 0;
	for (; i < 5; ++i) {
		tracker.process(test::viewOf(face), i * kFrameNs, r);
		ASSERT_TRUE(r.found);
	}
	int lostAfter = -1;
	for (int k = 0; k < 40; ++k, ++i) {
		tracker.process(test::viewOf(empty), i * kFrameNs, r);
		if (!r.found) {
			lostAfter = k;
			break;
		}
	}
	ASSERT_GE(lostAfter, 0) << "the tracker never noticed the face had gone";
	// At worst two re-checks by the detector (every 10 frames).
	EXPECT_LE(lostAfter, 2 * FaceTrackerSettings {}.verifyEveryFrames);
	EXPECT_FALSE(tracker.tracking());
	const int searches = detector.fullSearches;
	tracker.process(test::viewOf(empty), ++i * kFrameNs, r);
	EXPECT_FALSE(r.found);
	EXPECT_EQ(detector.fullSearches, searches + 1); // no track: the detector runs
	tracker.process(test::viewOf(face), ++i * kFrameNs, r);
	EXPECT_TRUE(r.found);
	EXPECT_EQ(r.state, TrackState::Detected);
}

TEST_F(FaceTrackerTest, EmptyAndTinyFramesFindNothing)
{
	FaceTracker tracker(*cascade_, *estimator_);
	FaceResult r;
	tracker.process(ImageView {}, 0, r);
	EXPECT_FALSE(r.found);
	std::uint8_t px[3] = { 1, 2, 3 };
	tracker.process(packedView(px, PixelFormat::Bgr888, 1, 1), kFrameNs, r);
	EXPECT_FALSE(r.found);
	tracker.locate(packedView(px, PixelFormat::Bgr888, 1, 1), r);
	EXPECT_FALSE(r.found);
}

TEST_F(FaceTrackerTest, TrackingAllocatesNothingBetweenReChecks)
{
	FaceTrackerSettings s;
	s.verifyEveryFrames = 1000; // no detector re-check inside the counted frames
	FaceTracker tracker(*cascade_, *estimator_, s);
	const cv::Mat frame = callFrame(0);
	const ImageView view = test::viewOf(frame);
	FaceResult r;
	for (int i = 0; i < 5; ++i)
		tracker.process(view, i * kFrameNs, r);
	ASSERT_TRUE(r.found);
	const long before = test::allocationCount();
	for (int i = 5; i < 65; ++i)
		tracker.process(view, i * kFrameNs, r);
	const long allocations = test::allocationCount() - before;
	EXPECT_TRUE(r.found);
	EXPECT_EQ(allocations, 0);
}

TEST_F(FaceTrackerTest, FindsCallFramedFacesAtTheDetectorDefaults)
{
	// The box's own detector settings: faces from a fifth of the frame height up.
	for (auto [w, h] : { std::pair { 640, 480 }, { 1280, 720 }, { 320, 240 } }) {
		cv::Mat frame;
		cv::resize(photo_(cv::Rect(60, 0, 400, 300)), frame, cv::Size(w, h), 0, 0, cv::INTER_AREA);
		FaceBox box;
		ASSERT_EQ(cascade_->detect(test::viewOf(frame), nullptr, &box, 1), 1) << w << "x" << h;
		// The astronaut's face: around x 0.4–0.6, y 0.3–0.55 of the frame.
		EXPECT_NEAR((box.x + box.w / 2) / w, 0.5f, 0.1f);
		EXPECT_NEAR((box.y + box.h / 2) / h, 0.45f, 0.12f);
	}
}

} // namespace
} // namespace moodcam
