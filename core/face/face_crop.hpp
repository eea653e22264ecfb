// Cuts the face square out of a frame and resizes it to the landmark network's 112×112 input.
#pragma once

#include "core/base/image.hpp"
#include "core/face/face_types.hpp"

namespace moodcam {

// face-api's framing: the box padded to a square about its centre.
FaceSquare squareAround(const FaceBox &box) noexcept;

// The square the network sees for a detector box and for the previous frame's landmarks
// (tracking): both are squareAround() of the box (the landmarks' bounding box when tracking).
FaceSquare squareFromDetection(const FaceBox &detection) noexcept;
FaceSquare squareFromLandmarks(const Landmarks &landmarks) noexcept;
// Bounding box of the landmarks.
FaceBox boundsOf(const Landmarks &landmarks) noexcept;

// Bilinear resampling of `square` into out [size][size][3] RGB (0..255 floats), with the
// TensorFlow resize convention (source = destination · side / size, no half-pixel offset).
// Pixels outside the frame are black, as face-api's square padding is.
void sampleSquare(const ImageView &frame, const FaceSquare &square, int size, float *out) noexcept;

// (v − mean RGB) / 255, the network's input normalisation; in place is fine.
void normaliseForLandmarks(const float *rgb, int count, float *out) noexcept;

} // namespace moodcam
