// What the face front end reports per frame: box, 68 landmarks, confidence.
#pragma once

#include <array>

namespace moodcam {

inline constexpr int kNumLandmarks = 68;

struct Point2f {
	float x = 0.0f;
	float y = 0.0f;
};

// Axis-aligned box in frame pixels.
struct FaceBox {
	float x = 0.0f;
	float y = 0.0f;
	float w = 0.0f;
	float h = 0.0f;

	float area() const noexcept { return w * h; }
};

// The square region the landmark network sees, in frame pixels (may extend past the frame).
// Only the pixels of [x0, x1) × [y0, y1) are read; the rest of the square is black, as face-api pads
// its face box to a square. The default reads everything inside the frame.
struct FaceSquare {
	float x = 0.0f;
	float y = 0.0f;
	float side = 0.0f;
	int x0 = -kUnbounded, y0 = -kUnbounded, x1 = kUnbounded, y1 = kUnbounded;

	static constexpr int kUnbounded = 1 << 24;
};

using Landmarks = std::array<Point2f, kNumLandmarks>;

enum class TrackState : unsigned char {
	None, // no face
	Detected, // found by the detector this frame
	Tracked, // followed from the previous frame's landmarks
};

struct FaceResult {
	bool found = false;
	TrackState state = TrackState::None;
	FaceBox box; // bounding box of the landmarks
	Landmarks landmarks {}; // filtered, frame pixels, iBUG-68 order
	float confidence = 0.0f; // 0..1; below the tracker's threshold the face counts as lost
};

// Mean of landmarks first..last (inclusive), e.g. an eye's centre.
inline Point2f meanPoint(const Landmarks &l, int first, int last) noexcept
{
	Point2f m;
	for (int i = first; i <= last; ++i)
		m.x += l[i].x, m.y += l[i].y;
	const float n = static_cast<float>(last - first + 1);
	return { m.x / n, m.y / n };
}

// iBUG-68 index ranges used by geometry checks.
namespace ibug {
inline constexpr int kJawFirst = 0, kJawLast = 16;
inline constexpr int kRightEyeFirst = 36, kRightEyeLast = 41; // the subject's right eye (image left)
inline constexpr int kLeftEyeFirst = 42, kLeftEyeLast = 47;
inline constexpr int kNoseTip = 30;
inline constexpr int kMouthRight = 48, kMouthLeft = 54;
inline constexpr int kChin = 8;
} // namespace ibug

} // namespace moodcam
