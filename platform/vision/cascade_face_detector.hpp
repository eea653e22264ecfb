// Face detection with an OpenCV LBP cascade on a downscaled grey frame.
#pragma once

#include "core/base/status.hpp"
#include "core/face/face_detector.hpp"

#include <memory>
#include <string>

namespace moodcam {

struct CascadeSettings {
	// Smallest face searched, as a fraction of the searched height. The frame is downscaled so
	// that such a face just fills the cascade's window: a larger fraction searches faster.
	// 0.2 suits a video call (the face is a quarter to a half of the picture); photos need less.
	float minFaceFraction = 0.2f;
	// The same within a search region (a tracker's re-check, where the face fills most of it).
	float roiMinFaceFraction = 0.3f;
	double scaleFactor = 1.3;
	int minNeighbors = 3;
};

class CascadeFaceDetector final : public FaceDetector
{
public:
	// Fails with a message naming the file when it is missing or not a cascade.
	static Result<std::unique_ptr<CascadeFaceDetector>> open(const std::string &path, const CascadeSettings &settings = {});
	~CascadeFaceDetector() override;

	int detect(const ImageView &frame, const FaceBox *roi, FaceBox *faces, int maxFaces) noexcept override;

private:
	CascadeFaceDetector();
	struct Impl;
	std::unique_ptr<Impl> impl_;
};

} // namespace moodcam
