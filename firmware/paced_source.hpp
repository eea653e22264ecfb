// Makes a file source behave like a camera: frames at a fixed rate, whether or not we keep up.
#pragma once

#include "core/base/clock.hpp"
#include "platform/api/camera_source.hpp"

#include <memory>

namespace moodcam {

class PacedSource final : public CameraSource
{
public:
	PacedSource(std::unique_ptr<CameraSource> inner, double fps, Clock &clock) : inner_(std::move(inner)), fps_(fps), clock_(clock) {}

	Status open() override
	{
		MOODCAM_TRY(inner_->open());
		info_ = inner_->info();
		info_.fps = fps_;
		info_.live = true;
		info_.description += " (paced at " + std::to_string(static_cast<int>(fps_)) + " fps)";
		nextNs_ = clock_.nowNs();
		return Status::ok();
	}
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override
	{
		clock_.sleepUntilNs(nextNs_);
		lastNs_ = nextNs_;
		nextNs_ += static_cast<std::int64_t>(1e9 / fps_);
		return inner_->read(dst);
	}
	std::int64_t lastTimestampNs() const noexcept override { return lastNs_; }
	const char *lastError() const noexcept override { return inner_->lastError(); }
	void interrupt() noexcept override { inner_->interrupt(); }

private:
	std::unique_ptr<CameraSource> inner_;
	double fps_;
	Clock &clock_;
	SourceInfo info_;
	std::int64_t nextNs_ = 0;
	std::int64_t lastNs_ = -1;
};

} // namespace moodcam
