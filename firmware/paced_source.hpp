// Makes a file source behave like a camera: frames at a fixed rate, whether or not we keep up.
#pragma once

#include "core/base/clock.hpp"
#include "platform/api/camera_source.hpp"

#include <atomic>
#include <memory>

namespace moodcam {

class PacedSource final : public CameraSource
{
public:
	PacedSource(std::unique_ptr<CameraSource> inner, double fps, Clock &clock);

	Status open() override;
	const SourceInfo &info() const noexcept override { return info_; }
	// Waits for the next frame time, then reads. When reading falls more than a frame behind the
	// schedule, the schedule restarts from now, as a sensor's would: late frames are not "old".
	ReadResult read(const ImageView &dst) noexcept override;
	std::int64_t lastTimestampNs() const noexcept override { return lastNs_; }
	const char *lastError() const noexcept override { return inner_->lastError(); }
	void interrupt() noexcept override;

	std::int64_t scheduleRestarts() const noexcept { return restarts_; }

private:
	std::unique_ptr<CameraSource> inner_;
	std::int64_t periodNs_;
	Clock &clock_;
	SourceInfo info_;
	std::int64_t nextNs_ = -1; // -1: the first read starts the schedule
	std::int64_t lastNs_ = -1;
	std::int64_t restarts_ = 0;
	std::atomic<bool> interrupted_ { false };
};

} // namespace moodcam
