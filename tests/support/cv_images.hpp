// Test images through OpenCV: seeded noise (incompressible, so lossless paths are really tested),
// a cv::Mat header over an OwnedImage, and an ImageView over a cv::Mat.
#pragma once

#include "core/base/owned_image.hpp"
#include "platform/file/cv_view.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <string>

#include <random>

namespace moodcam::test {

inline cv::Mat noiseImage(int width, int height, unsigned seed)
{
	cv::Mat m(height, width, CV_8UC3);
	std::mt19937 rng(seed);
	for (std::size_t i = 0; i < m.total() * 3; ++i)
		m.data[i] = static_cast<std::uint8_t>(rng());
	return m;
}

// Frame `index` of a video saved as an image (a face held still, for paced inputs); false when
// the video has no such frame or the image cannot be written.
inline bool saveVideoFrame(const std::string &video, int index, const std::string &image)
{
	cv::VideoCapture clip(video);
	cv::Mat frame;
	for (int i = 0; i <= index; ++i)
		if (!clip.read(frame))
			return false;
	return cv::imwrite(image, frame);
}

// A BGR888 OwnedImage seen as a cv::Mat (no copy).
inline cv::Mat matOf(OwnedImage &image)
{
	return cv::Mat(image.view().height, image.view().width, CV_8UC3, image.data(), image.view().strides[0]);
}

// A CV_8UC3 cv::Mat seen as a Bgr888 ImageView (no copy; the view keeps the Mat's row stride).
inline ImageView bgrView(cv::Mat &m) { return bgrViewOf(m); }

} // namespace moodcam::test
