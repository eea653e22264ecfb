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
	// As detect(), and writes each face's confidence in [0, 1] to scores[i]. Detectors without a
	// confidence report 1.
	virtual int detectScored(const ImageView &frame, const FaceBox *roi, FaceBox *faces, float *scores, int maxFaces) noexcept
	{
		const int n = detect(frame, roi, faces, maxFaces);
		for (int i = 0; i < n; ++i)
			scores[i] = 1.0f;
		return n;
	}
};

} // namespace moodcam
