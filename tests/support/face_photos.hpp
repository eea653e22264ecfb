// The test photos (astronaut and face-api's demo photos) and the faces the detector finds in them.
#pragma once

#include "core/face/face_crop.hpp"
#include "core/nn/model_file.hpp"
#include "platform/vision/cascade_face_detector.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace moodcam::test {

inline const char *kDetectorPath = "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml";

inline std::string landmarkModelPath() { return MOODCAM_MODEL_DIR "/landmarks.mcm"; }

inline std::vector<std::string> facePhotoPaths()
{
	std::vector<std::string> p { MOODCAM_ASSET_DIR "/astronaut.png" };
	for (int i = 1; i <= 6; ++i)
		p.push_back(MOODCAM_ASSET_DIR "/face-api/demo/sample" + std::to_string(i) + ".jpg");
	return p;
}

// Empty when something is missing; `why` then says what.
inline std::string missingFaceAssets()
{
	std::error_code ec;
	if (!std::filesystem::exists(landmarkModelPath(), ec))
		return "no converted model at " + landmarkModelPath() + " (the native build makes it)";
	for (const std::string &p : facePhotoPaths())
		if (!std::filesystem::exists(p, ec))
			return "no test photo " + p + " (tools/setup.sh fetches it)";
	if (!std::filesystem::exists(kDetectorPath, ec))
		return std::string("no face cascade at ") + kDetectorPath + " (Debian opencv-data)";
	return {};
}

struct PhotoFace {
	std::string photo;
	cv::Mat image; // BGR, shared between the faces of one photo
	FaceBox box;
};

inline std::vector<PhotoFace> detectPhotoFaces()
{
	std::vector<PhotoFace> faces;
	auto detector = CascadeFaceDetector::open(kDetectorPath, CascadeSettings { 0.03f, 0.3f, 1.1, 4 });
	if (!detector)
		return faces;
	for (const std::string &path : facePhotoPaths()) {
		cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
		if (img.cols > 960) // the demo photos are 1920 wide; half size keeps every face above 60 px
			cv::resize(img, img, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
		FaceBox boxes[16];
		const int n = (*detector)->detect(packedView(img.data, PixelFormat::Bgr888, img.cols, img.rows), nullptr, boxes, 16);
		for (int i = 0; i < n; ++i)
			faces.push_back({ path, img, boxes[i] });
	}
	return faces;
}

inline ImageView viewOf(const cv::Mat &m) { return packedView(m.data, PixelFormat::Bgr888, m.cols, m.rows); }

} // namespace moodcam::test
