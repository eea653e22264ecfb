// The face detector interface: run only when there is no track (DESIGN.md §1).
#pragma once

#include "core/base/image.hpp"
#include "core/face/face_types.hpp"

namespace moodcam {

class FaceDetector
{
public:
	virtual ~FaceDetector() = default;
	// Writes up to maxFaces boxes (frame pixels), largest first, and returns how many.
	// With roi, only that part of the frame is searched. Never throws; a failure finds nothing.
	virtual int detect(const ImageView &frame, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept = 0;
};

} // namespace moodcam
