// Real-face test material: a photo's face framed as a video call (face centred, a given share of
// the frame height), and the list of real photos and their faces (tests/data/real_faces/photos.json).
#pragma once

#include "core/face/face_types.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace moodcam::synth {

// The similarity that maps photo pixels to frame pixels: frame = photo · scale + offset.
struct CallFraming {
	float scale = 1.0f;
	Point2f offset;

	Point2f toFrame(Point2f p) const noexcept { return { p.x * scale + offset.x, p.y * scale + offset.y }; }
};

// The face box centred in a width × height frame, its height `faceFraction` of the frame's; what
// lies outside the photo is black. Area resampling when shrinking, so no aliasing on big photos.
inline cv::Mat frameAsCall(const cv::Mat &photo, const FaceBox &face, float faceFraction, cv::Size size, CallFraming *framing = nullptr)
{
	const double scale = faceFraction * size.height / face.h;
	const double cx = face.x + 0.5 * face.w, cy = face.y + 0.5 * face.h;
	// The photo region that becomes the frame, in whole photo pixels.
	const int x0 = static_cast<int>(std::floor(cx - 0.5 * size.width / scale));
	const int y0 = static_cast<int>(std::floor(cy - 0.5 * size.height / scale));
	const int w = static_cast<int>(std::ceil(size.width / scale)), h = static_cast<int>(std::ceil(size.height / scale));
	cv::Mat region(h, w, photo.type(), cv::Scalar::all(0));
	const cv::Rect inside = cv::Rect(x0, y0, w, h) & cv::Rect(0, 0, photo.cols, photo.rows);
	if (!inside.empty())
		photo(inside).copyTo(region(cv::Rect(inside.x - x0, inside.y - y0, inside.width, inside.height)));
	cv::Mat out;
	cv::resize(region, out, size, 0, 0, scale < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
	if (framing) {
		// cv::resize maps pixel centres: (p + 0.5) · s − 0.5, with s the per-axis ratio.
		const float sx = static_cast<float>(size.width) / w;
		framing->scale = sx;
		framing->offset = { (0.5f - x0) * sx - 0.5f, (0.5f - y0) * static_cast<float>(size.height) / h - 0.5f };
	}
	return out;
}

struct RealFace {
	FaceBox box; // upstream face-api's TinyFaceDetector box in the photo
	std::string expression; // upstream FaceExpressionNet's top class on the photo
};

struct RealPhoto {
	std::string path;
	std::vector<RealFace> faces;
};

// Reads photos.json; "assets:" paths resolve under assetDir, "shared:" under sharedDir. Empty when
// the list cannot be read.
inline std::vector<RealPhoto> readRealPhotos(const std::string &listPath, const std::string &assetDir, const std::string &sharedDir)
{
	std::vector<RealPhoto> photos;
	std::ifstream in(listPath);
	if (!in)
		return photos;
	const nlohmann::json list = nlohmann::json::parse(in, nullptr, false);
	if (!list.is_array())
		return photos;
	for (const auto &p : list) {
		RealPhoto photo;
		std::string name = p.value("photo", "");
		if (name.rfind("assets:", 0) == 0)
			photo.path = assetDir + "/" + name.substr(7);
		else if (name.rfind("shared:", 0) == 0)
			photo.path = sharedDir + "/" + name.substr(7);
		else
			continue;
		for (const auto &f : p.value("faces", nlohmann::json::array())) {
			const auto &b = f.at("box");
			photo.faces.push_back({ { b[0].get<float>(), b[1].get<float>(), b[2].get<float>(), b[3].get<float>() },
						f.value("expression", "") });
		}
		photos.push_back(std::move(photo));
	}
	return photos;
}

// A file-name stem for face k of a photo ("sample3_f1").
inline std::string framedName(const std::string &photoPath, int face)
{
	std::string stem = photoPath.substr(photoPath.find_last_of('/') + 1);
	stem = stem.substr(0, stem.find_last_of('.'));
	return stem + "_f" + std::to_string(face);
}

} // namespace moodcam::synth
