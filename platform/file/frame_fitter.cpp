#include "platform/file/frame_fitter.hpp"

#include "core/base/color_convert.hpp"
#include "platform/file/cv_view.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>

namespace moodcam {

struct FrameFitter::Buffers {
	cv::Mat bgr; // src in BGR, when it came in another format
	cv::Mat scaled; // src at dst's size, when dst is not BGR
};

namespace {

// src to out's size, keeping its proportions unless told to stretch. out is allocated already.
void scale(const cv::Mat &src, cv::Mat &out, FrameFit mode)
{
	const int w = out.cols, h = out.rows;
	// Which of the two is wider, compared without rounding: src.cols / src.rows against w / h.
	const std::int64_t across = std::int64_t { src.cols } * h, down = std::int64_t { src.rows } * w;
	if (mode == FrameFit::Stretch || across == down) {
		cv::resize(src, out, out.size(), 0, 0, cv::INTER_AREA);
		return;
	}
	if (mode == FrameFit::Crop) { // the middle of src with the frame's proportions, scaled to fill it
		cv::Rect roi(0, 0, src.cols, src.rows);
		if (across > down)
			roi.width = std::max(1, static_cast<int>(down / h)), roi.x = (src.cols - roi.width) / 2;
		else
			roi.height = std::max(1, static_cast<int>(across / w)), roi.y = (src.rows - roi.height) / 2;
		cv::resize(src(roi), out, out.size(), 0, 0, cv::INTER_AREA);
		return;
	}
	// Letterbox: all of src, scaled to fit, centred on black.
	cv::Size inner(w, h);
	if (across > down)
		inner.height = std::max(1, static_cast<int>(std::int64_t { src.rows } * w / src.cols));
	else
		inner.width = std::max(1, static_cast<int>(std::int64_t { src.cols } * h / src.rows));
	out.setTo(cv::Scalar::all(0));
	cv::Mat into = out(cv::Rect((w - inner.width) / 2, (h - inner.height) / 2, inner.width, inner.height));
	cv::resize(src, into, inner, 0, 0, cv::INTER_AREA);
}

} // namespace

FrameFitter::FrameFitter(FrameFit mode) : mode_(mode), buffers_(std::make_unique<Buffers>()) {}
FrameFitter::~FrameFitter() = default;
FrameFitter::FrameFitter(FrameFitter &&) noexcept = default;
FrameFitter &FrameFitter::operator=(FrameFitter &&) noexcept = default;

bool FrameFitter::fit(const ImageView &src, const ImageView &dst) noexcept
{
	if (src.empty() || dst.empty())
		return false;
	if (src.width == dst.width && src.height == dst.height)
		return convertImage(src, dst);
	try {
		Buffers &b = *buffers_;
		cv::Mat from;
		if (src.format == PixelFormat::Bgr888) {
			from = bgrMatOf(src);
		} else {
			b.bgr.create(src.height, src.width, CV_8UC3);
			if (!convertImage(src, bgrViewOf(b.bgr)))
				return false;
			from = b.bgr;
		}
		// A BGR destination is scaled into directly; any other is scaled, then converted.
		cv::Mat into;
		if (dst.format == PixelFormat::Bgr888) {
			into = bgrMatOf(dst);
		} else {
			b.scaled.create(dst.height, dst.width, CV_8UC3);
			into = b.scaled;
		}
		scale(from, into, mode_);
		return dst.format == PixelFormat::Bgr888 || convertImage(bgrViewOf(b.scaled), dst);
	} catch (const cv::Exception &) {
		return false;
	}
}

} // namespace moodcam
