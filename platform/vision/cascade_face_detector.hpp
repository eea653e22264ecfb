// Face detection with an OpenCV LBP cascade on a downscaled grey frame.
#pragma once

#include "core/base/status.hpp"
#include "core/face/face_detector.hpp"

#include <memory>
#include <string>

namespace moodcam {

struct CascadeSettings {
	int maxWidth = 480; // the grey frame (or roi) is downscaled to at most this width
	int minFacePx = 24; // smallest face searched, in downscaled pixels
	double scaleFactor = 1.1;
	int minNeighbors = 4;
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
