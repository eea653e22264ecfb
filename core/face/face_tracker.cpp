// Detection on loss, tracking from the previous landmarks, plausibility, verification, smoothing.
#include "core/face/face_tracker.hpp"

#include "core/face/face_crop.hpp"

#include <algorithm>
#include <cmath>

namespace moodcam {

namespace {

// 1 inside [lo, hi], falling linearly to 0 over `margin` (default: half the window) on either side.
float window(float v, float lo, float hi, float margin = -1.0f) noexcept
{
	if (!std::isfinite(v))
		return 0.0f;
	if (margin <= 0.0f)
		margin = 0.5f * (hi - lo);
	if (v < lo)
		return std::max(0.0f, 1.0f - (lo - v) / margin);
	if (v > hi)
		return std::max(0.0f, 1.0f - (v - hi) / margin);
	return 1.0f;
}

} // namespace

float interOcularDistance(const Landmarks &l) noexcept
{
	const Point2f r = meanPoint(l, ibug::kRightEyeFirst, ibug::kRightEyeLast),
		      e = meanPoint(l, ibug::kLeftEyeFirst, ibug::kLeftEyeLast);
	return std::hypot(e.x - r.x, e.y - r.y);
}

float landmarkPlausibility(const Landmarks &l, const FaceSquare &sq) noexcept
{
	const Point2f er = meanPoint(l, ibug::kRightEyeFirst, ibug::kRightEyeLast),
		      el = meanPoint(l, ibug::kLeftEyeFirst, ibug::kLeftEyeLast);
	const float iod = std::hypot(el.x - er.x, el.y - er.y);
	if (!(iod > 1e-3f) || !(sq.side > 0.0f))
		return 0.0f;
	// Face frame: u along the eye line (image left → right), v down the face, unit = iod.
	const Point2f u { (el.x - er.x) / iod, (el.y - er.y) / iod }, v { -u.y, u.x };
	const Point2f mid { 0.5f * (er.x + el.x), 0.5f * (er.y + el.y) };
	auto across = [&](Point2f p) { return ((p.x - mid.x) * u.x + (p.y - mid.y) * u.y) / iod; };
	auto down = [&](Point2f p) { return ((p.x - mid.x) * v.x + (p.y - mid.y) * v.y) / iod; };
	const Point2f mouth = { 0.5f * (l[ibug::kMouthRight].x + l[ibug::kMouthLeft].x),
				0.5f * (l[ibug::kMouthRight].y + l[ibug::kMouthLeft].y) };
	const float nose = down(l[ibug::kNoseTip]), mouthDown = down(mouth), chin = down(l[ibug::kChin]);
	const Point2f j0 = l[ibug::kJawFirst], j1 = l[ibug::kJawLast];
	const float jaw = std::hypot(j1.x - j0.x, j1.y - j0.y) / iod;
	const float roll = std::atan2(u.y, u.x) * 57.2957795f;

	float s = 1.0f;
	s *= window(iod / sq.side, 0.2f, 0.6f, 0.05f);
	s *= window(roll, -50.0f, 50.0f);
	s *= window(nose, 0.35f, 1.3f);
	s *= window(std::fabs(across(l[ibug::kNoseTip])), 0.0f, 0.6f);
	s *= window(mouthDown - nose, 0.15f, 1.0f);
	s *= window(chin - mouthDown, 0.25f, 1.4f);
	s *= window(jaw, 1.4f, 3.0f);
	// Every point inside the square (with a tenth of slack).
	int outside = 0;
	for (const Point2f &p : l)
		if (p.x < sq.x - 0.1f * sq.side || p.y < sq.y - 0.1f * sq.side || p.x > sq.x + 1.1f * sq.side ||
		    p.y > sq.y + 1.1f * sq.side)
			++outside;
	s *= window(static_cast<float>(outside), 0.0f, 4.0f);
	return s;
}

FaceTracker::FaceTracker(FaceDetector &detector, LandmarkEstimator &estimator, const FaceTrackerSettings &settings) noexcept
	: detector_(detector), estimator_(estimator), settings_(settings)
{}

void FaceTracker::reset() noexcept
{
	tracking_ = false;
	lostUser_ = false;
	otherCount_ = 0;
	framesSinceVerify_ = 0;
	missedVerifications_ = 0;
	detections_ = 0;
	for (OneEuroFilter &f : filters_)
		f.reset();
}

void FaceTracker::rememberOthers(const FaceBox *boxes, int n, const FaceSquare &square) noexcept
{
	otherCount_ = 0;
	for (int i = 0; i < n && otherCount_ < kMaxOthers; ++i) {
		const float x = boxes[i].x + 0.5f * boxes[i].w, y = boxes[i].y + 0.5f * boxes[i].h;
		if (!(x >= square.x && x <= square.x + square.side && y >= square.y && y <= square.y + square.side))
			others_[otherCount_++] = boxes[i];
	}
}

bool FaceTracker::acquire(const ImageView &frame, FaceSquare &square, bool avoidOthers) noexcept
{
	constexpr int kMaxFaces = 8;
	FaceBox found[kMaxFaces];
	++detections_;
	const int detected = detector_.detect(frame, nullptr, found, kMaxFaces);
	// While the user is waited for, a face where someone else was is that someone.
	FaceBox boxes[kMaxFaces];
	int n = 0;
	for (int i = 0; i < detected; ++i) {
		bool other = false;
		for (int k = 0; avoidOthers && k < otherCount_ && !other; ++k) {
			const FaceBox &o = others_[k];
			other = std::hypot(found[i].x + 0.5f * found[i].w - o.x - 0.5f * o.w,
					   found[i].y + 0.5f * found[i].h - o.y - 0.5f * o.h) < std::max(o.w, o.h);
		}
		if (!other)
			boxes[n++] = found[i];
	}
	if (n < 1)
		return false;
	// Several people: the largest face near the centre, the one the call is about; a face of the
	// same size at the frame's corner counts a quarter as much.
	const float cx = 0.5f * static_cast<float>(frame.width), cy = 0.5f * static_cast<float>(frame.height);
	const float halfDiagonal = std::hypot(cx, cy);
	int best = 0;
	float bestScore = -1.0f;
	for (int i = 0; i < n; ++i) {
		const FaceBox &b = boxes[i];
		const float r = std::min(1.0f, std::hypot(b.x + 0.5f * b.w - cx, b.y + 0.5f * b.h - cy) / halfDiagonal);
		const float score = b.area() * (1.0f - 0.75f * r);
		if (score > bestScore)
			bestScore = score, best = i;
	}
	const FaceBox box = boxes[best];
	detectedBox_ = box;
	square = squareFromDetection(box);
	rememberOthers(found, detected, square);
	return true;
}

float FaceTracker::estimate(const ImageView &frame, const FaceSquare &square, Landmarks &raw) noexcept
{
	estimator_.estimate(frame, square, raw);
	return landmarkPlausibility(raw, square);
}

void FaceTracker::smooth(const Landmarks &raw, std::int64_t timestampNs, Landmarks &out) noexcept
{
	const float dtS = static_cast<float>(timestampNs - lastNs_) * 1e-9f;
	lastNs_ = timestampNs;
	OneEuroSettings s = settings_.smoothing;
	s.beta /= std::max(1.0f, interOcularDistance(raw)); // beta is per inter-ocular distance per second
	for (int i = 0; i < kNumLandmarks; ++i)
		out[i] = { filters_[2 * i].filter(raw[i].x, dtS, s), filters_[2 * i + 1].filter(raw[i].y, dtS, s) };
}

void FaceTracker::process(const ImageView &frame, std::int64_t timestampNs, FaceResult &out) noexcept
{
	out = FaceResult {};
	if (frame.empty()) {
		tracking_ = false;
		return;
	}
	FaceSquare square;
	TrackState state = TrackState::Tracked;
	if (tracking_) {
		square = squareAround(boxAround(last_, framing_));
	} else {
		for (OneEuroFilter &f : filters_)
			f.reset();
		const bool waiting = lostUser_ && static_cast<double>(timestampNs - lostNs_) <= settings_.waitForTheUserS * 1e9;
		if (!acquire(frame, square, waiting))
			return;
		lostUser_ = false;
		state = TrackState::Detected;
		missedVerifications_ = 0;
		framesSinceVerify_ = 0;
	}
	Landmarks raw;
	float confidence = estimate(frame, square, raw);
	if (state == TrackState::Detected && confidence >= settings_.minConfidence) {
		// The track keeps the detection's framing of the face; a box unlike face-api's detector's
		// (out of its range) is brought to it and the face estimated again in that one.
		framing_ = framingOf(detectedBox_, raw);
		const FaceSquare refined = squareAround(boxAround(raw, framing_));
		if (refined.x != square.x || refined.y != square.y || refined.side != square.side) {
			Landmarks again;
			const float c = estimate(frame, refined, again);
			if (c >= confidence)
				raw = again, confidence = c, square = refined;
		}
	} else if (state == TrackState::Tracked && ++framesSinceVerify_ >= settings_.verifyEveryFrames) {
		// The network always draws a face; the detector confirms there is one on the track: a face
		// whose centre lies in the square. The whole frame is searched, as at detection: a CNN
		// detector, trained on whole pictures, misses a face that fills a small search region.
		framesSinceVerify_ = 0;
		constexpr int kMaxFaces = 8;
		FaceBox found[kMaxFaces];
		const int n = detector_.detect(frame, nullptr, found, kMaxFaces);
		bool confirmed = false;
		for (int i = 0; i < n && !confirmed; ++i) {
			const float x = found[i].x + 0.5f * found[i].w, y = found[i].y + 0.5f * found[i].h;
			confirmed = x >= square.x && x <= square.x + square.side && y >= square.y && y <= square.y + square.side;
		}
		missedVerifications_ = confirmed ? 0 : missedVerifications_ + 1;
		if (confirmed)
			rememberOthers(found, n, square);
	}
	if (missedVerifications_ > 0)
		confidence *= missedVerifications_ >= settings_.maxMissedVerifications ? 0.0f : 0.75f;
	if (confidence < settings_.minConfidence) {
		if (tracking_) { // the user's face, lost now: waited for
			lostUser_ = true;
			lostNs_ = timestampNs;
		}
		tracking_ = false;
		out.confidence = confidence;
		return;
	}
	tracking_ = true;
	last_ = raw;
	out.found = true;
	out.state = state;
	out.confidence = confidence;
	smooth(raw, timestampNs, out.landmarks);
	out.box = boundsOf(out.landmarks);
}

void FaceTracker::locate(const ImageView &frame, FaceResult &out) noexcept
{
	reset();
	out = FaceResult {};
	FaceSquare square;
	if (frame.empty() || !acquire(frame, square))
		return;
	Landmarks raw;
	float confidence = estimate(frame, square, raw);
	const FaceSquare refined = squareAround(boxAround(raw, framingOf(detectedBox_, raw)));
	Landmarks again;
	const float c = estimate(frame, refined, again);
	if (c >= confidence)
		raw = again, confidence = c;
	out.confidence = confidence;
	if (confidence < settings_.minConfidence)
		return;
	out.found = true;
	out.state = TrackState::Detected;
	out.landmarks = raw;
	out.box = boundsOf(raw);
}

} // namespace moodcam
