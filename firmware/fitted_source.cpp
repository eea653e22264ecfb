#include "firmware/fitted_source.hpp"

#include <string>

namespace moodcam {

namespace {

const char *fittedWord(FrameFit fit) noexcept
{
	switch (fit) {
	case FrameFit::Crop:
		return "cropped";
	case FrameFit::Letterbox:
		return "letterboxed";
	case FrameFit::Stretch:
		return "stretched";
	}
	return "fitted";
}

} // namespace

FittedSource::FittedSource(std::unique_ptr<CameraSource> inner, int width, int height, FrameFit fit)
	: inner_(std::move(inner)), width_(width), height_(height), fitter_(fit)
{}

Status FittedSource::open()
{
	camera_ = OwnedImage();
	MOODCAM_TRY(inner_->open());
	info_ = inner_->info();
	if (info_.width == width_ && info_.height == height_)
		return Status::ok();
	if (info_.width <= 0 || info_.height <= 0)
		return invalidArgument(info_.description + ": gives frames of " + std::to_string(info_.width) + "x" +
				       std::to_string(info_.height));
	camera_ = OwnedImage(PixelFormat::Bgr888, info_.width, info_.height);
	info_.description +=
		std::string(", ") + fittedWord(fitter_.mode()) + " to " + std::to_string(width_) + "x" + std::to_string(height_);
	info_.width = width_;
	info_.height = height_;
	return Status::ok();
}

ReadResult FittedSource::read(const ImageView &dst) noexcept
{
	ownError_ = false;
	if (!fitting())
		return inner_->read(dst);
	if (dst.width != width_ || dst.height != height_) {
		error_.set("camera: frame buffer is %dx%d, frames are %dx%d", dst.width, dst.height, width_, height_);
		ownError_ = true;
		return ReadResult::Error;
	}
	const ReadResult r = inner_->read(camera_.view());
	if (r != ReadResult::Frame)
		return r;
	if (!fitter_.fit(camera_.view(), dst)) {
		error_.set("camera: cannot bring a %dx%d frame to %dx%d %s", camera_.view().width, camera_.view().height, dst.width,
			   dst.height, pixelFormatName(dst.format));
		ownError_ = true;
		return ReadResult::Error;
	}
	return ReadResult::Frame;
}

const char *FittedSource::lastError() const noexcept { return ownError_ ? error_.c_str() : inner_->lastError(); }

} // namespace moodcam
