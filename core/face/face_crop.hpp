// Cuts the face square out of a frame and resizes it to the landmark network's 112×112 input.
#pragma once

#include "core/base/image.hpp"
#include "core/face/face_types.hpp"

namespace moodcam {

// face-api's framing of a face box: the box in whole pixels (each of x, y, w, h floored, as its
// Box.floor()), padded to a square about its centre with black — round(d/2) pixels after the box
// and the rest before, d the difference of the sides. The network was trained on such crops.
FaceSquare squareAround(const FaceBox &box) noexcept;

// Where a detector's box sits around the face it framed, in units of the landmarks' bounding box:
// the box centre's offset from the landmarks' centre, and its width and height.
struct BoxFraming {
	float shiftX = 0.0f, shiftY = 0.0f;
	float width = 1.0f, height = 1.0f;
};

// face-api 1.7.15's TinyFaceDetector against its own landmarks on 46 faces of the real test photos
// (tests/data/real_faces/: the photos, and their faces framed as calls), mean and standard
// deviation of each term.
inline constexpr BoxFraming kDetectorFraming { -0.013f, 0.001f, 1.391f, 1.322f };
inline constexpr BoxFraming kDetectorFramingSd { 0.038f, 0.047f, 0.140f, 0.134f };

// The framing of `box` around `landmarks`, each term clamped to kDetectorFraming ± 2 sd, so a
// box of another convention (the LBP cascade's is tighter) is brought to the network's.
BoxFraming framingOf(const FaceBox &box, const Landmarks &landmarks) noexcept;
// The box with that framing around these landmarks. Tracking frames the next frame's face with
// the framing its detection had, so the network sees the face as it did then, not the tighter box
// of its own points, which shrinks the face a little more every frame.
FaceBox boxAround(const Landmarks &landmarks, const BoxFraming &framing = kDetectorFraming) noexcept;

// The square the network sees for a detector box and for the previous frame's landmarks.
FaceSquare squareFromDetection(const FaceBox &detection) noexcept;
FaceSquare squareFromLandmarks(const Landmarks &landmarks) noexcept;
// Bounding box of the landmarks.
FaceBox boundsOf(const Landmarks &landmarks) noexcept;

// Bilinear resampling of `square` into out [size][size][3] RGB (0..255 floats), with the
// TensorFlow resize convention (source = destination · side / size, no half-pixel offset).
// Pixels outside the frame or the square's box are black, as face-api's square padding is.
void sampleSquare(const ImageView &frame, const FaceSquare &square, int size, float *out) noexcept;

// (v − mean RGB) / 255, the network's input normalisation; in place is fine.
void normaliseForLandmarks(const float *rgb, int count, float *out) noexcept;

} // namespace moodcam
