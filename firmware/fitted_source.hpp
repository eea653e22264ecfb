// Brings a camera that delivers another size than asked to the pipeline's size, as input.fit says:
// a 4:3 webcam in a 16:9 call is cropped to fill it, not stretched. Frames of the asked size pass
// straight through.
#pragma once

#include "core/base/owned_image.hpp"
#include "platform/api/camera_source.hpp"
#include "platform/file/frame_fitter.hpp"

#include <memory>

namespace moodcam {

class FittedSource final : public CameraSource
{
public:
	FittedSource(std::unique_ptr<CameraSource> inner, int width, int height, FrameFit fit);

	// Opens the camera. When it gives another size, a frame of that size is allocated here, once.
	Status open() override;
	// width x height whatever the camera gives; the description says what it gives and how it is fitted.
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override;
	std::int64_t lastTimestampNs() const noexcept override { return inner_->lastTimestampNs(); }
	const char *lastError() const noexcept override;
	void interrupt() noexcept override { inner_->interrupt(); }

	bool fitting() const noexcept { return !camera_.view().empty(); }

private:
	std::unique_ptr<CameraSource> inner_;
	int width_;
	int height_;
	FrameFitter fitter_;
	OwnedImage camera_; // a frame as the camera gives it, when that is not width_ x height_
	SourceInfo info_;
	ErrorText error_;
	bool ownError_ = false;
};

} // namespace moodcam
