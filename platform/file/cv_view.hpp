// A CV_8UC3 cv::Mat seen as a Bgr888 ImageView, no copy (the view keeps the Mat's row stride): the
// seam between OpenCV's buffers and the pipeline's, for the adapters that decode with OpenCV.
#pragma once

#include "core/base/image.hpp"

#include <opencv2/core.hpp>

namespace moodcam {

inline ImageView bgrViewOf(const cv::Mat &m) noexcept
{
	ImageView v;
	v.planes[0] = m.data;
	v.strides[0] = m.step[0];
	v.width = m.cols;
	v.height = m.rows;
	v.format = PixelFormat::Bgr888;
	return v;
}

// The other way: a Bgr888 ImageView's pixels as a CV_8UC3 cv::Mat, no copy.
inline cv::Mat bgrMatOf(const ImageView &v) { return cv::Mat(v.height, v.width, CV_8UC3, v.planes[0], v.strides[0]); }

} // namespace moodcam
