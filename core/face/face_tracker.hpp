// Face front end per frame: detect when there is no track, otherwise follow the previous
// landmarks; 68 landmarks from the int8 network; a confidence; One Euro smoothing.
#pragma once

#include "core/face/face_crop.hpp"
#include "core/face/face_detector.hpp"
#include "core/face/landmark_estimator.hpp"
#include "core/face/one_euro_filter.hpp"

#include <array>
#include <cstdint>

namespace moodcam {

struct FaceTrackerSettings {
	float minConfidence = 0.5f; // below: the face is lost, the next frame detects again
	int verifyEveryFrames = 10; // re-check a track with the detector in its neighbourhood
	int maxMissedVerifications = 2; // a track the detector cannot confirm this often is dropped
	// A face lost (a hand over it, a turn away, blur) is waited for this long: the others the
	// detector saw beside it are not taken meanwhile, who would otherwise be followed (and
	// transformed) from then on. As long as the fit remembers the person (FitStageSettings::forgetAfterS).
	double waitForTheUserS = 2.0;
	// Smoothing in face units: coordinates are divided by the inter-ocular distance first, so the
	// same settings hold for near and far faces.
	OneEuroSettings smoothing { 0.5f, 4.0f, 2.0f };
};

// Plausibility of a 68-point shape in 0..1: the proportions and order of eyes, nose, mouth and
// jaw of a human face, and how well it fills the square it came from.
float landmarkPlausibility(const Landmarks &landmarks, const FaceSquare &square) noexcept;
// Distance between the eye centres (pixels).
float interOcularDistance(const Landmarks &landmarks) noexcept;

class FaceTracker
{
public:
	FaceTracker(FaceDetector &detector, LandmarkEstimator &estimator, const FaceTrackerSettings &settings = {}) noexcept;

	// Forgets the track and the smoothing state.
	void reset() noexcept;
	// One frame; timestampNs drives the smoothing. Allocation-free while tracking.
	void process(const ImageView &frame, std::int64_t timestampNs, FaceResult &out) noexcept;
	// A still image: detect, estimate, refine the framing once; no smoothing.
	void locate(const ImageView &frame, FaceResult &out) noexcept;

	bool tracking() const noexcept { return tracking_; }
	// Detector runs since reset() (for stats and tests).
	int detections() const noexcept { return detections_; }

private:
	// avoidOthers: not a face where one of others_ was (see waitForTheUserS).
	bool acquire(const ImageView &frame, FaceSquare &square, bool avoidOthers = false) noexcept;
	// The faces of a full-frame detection other than the tracked one (centre inside square).
	void rememberOthers(const FaceBox *boxes, int n, const FaceSquare &square) noexcept;
	float estimate(const ImageView &frame, const FaceSquare &square, Landmarks &raw) noexcept;
	void smooth(const Landmarks &raw, std::int64_t timestampNs, Landmarks &out) noexcept;

	FaceDetector &detector_;
	LandmarkEstimator &estimator_;
	FaceTrackerSettings settings_;
	bool tracking_ = false;
	Landmarks last_ {};
	FaceBox detectedBox_;
	BoxFraming framing_ = kDetectorFraming; // the last detection's box around its landmarks
	int framesSinceVerify_ = 0;
	int missedVerifications_ = 0;
	int detections_ = 0;
	std::int64_t lastNs_ = 0;
	// The other people the detector last saw beside the user, and when the user was lost.
	static constexpr int kMaxOthers = 8;
	std::array<FaceBox, kMaxOthers> others_ {};
	int otherCount_ = 0;
	bool lostUser_ = false;
	std::int64_t lostNs_ = 0;
	std::array<OneEuroFilter, 2 * kNumLandmarks> filters_ {};
};

} // namespace moodcam
