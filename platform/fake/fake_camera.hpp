// A scripted camera: a moving test pattern with the frame number stamped in, and injectable faults.
#pragma once

#include "core/base/clock.hpp"
#include "core/base/owned_image.hpp"
#include "platform/api/camera_source.hpp"

#include <atomic>
#include <cstdint>
#include <vector>

namespace moodcam {

struct FakeCameraScript {
	int width = 320;
	int height = 240;
	double fps = 30.0;
	bool live = true; // paces itself with the clock, like a sensor
	std::int64_t frames = -1; // -1: endless
	bool failOpen = false; // open() reports the camera as unplugged
	struct Fault {
		std::int64_t atRead; // 0-based read() call
		ReadResult result; // Timeout or Error instead of a frame
	};
	std::vector<Fault> faults;
};

class FakeCamera final : public CameraSource
{
public:
	// clock may be null for a non-live camera.
	FakeCamera(FakeCameraScript script, Clock *clock);

	Status open() override;
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override;
	std::int64_t lastTimestampNs() const noexcept override { return lastTimestampNs_; }
	const char *lastError() const noexcept override { return error_.c_str(); }
	void interrupt() noexcept override { interrupted_.store(true); }

	std::int64_t framesDelivered() const noexcept { return delivered_.load(); }

	// The pattern frame n would have; tests compare sink output with it. dst is BGR888.
	static void drawPattern(const ImageView &dst, std::uint64_t n) noexcept;
	// The frame number stamped into the first 8 pixels of a BGR888 pattern frame.
	static std::uint64_t stampOf(const ImageView &bgr) noexcept;

private:
	FakeCameraScript script_;
	Clock *clock_;
	SourceInfo info_;
	ErrorText error_;
	std::int64_t reads_ = 0;
	std::atomic<std::int64_t> delivered_ { 0 };
	std::int64_t nextDueNs_ = 0;
	std::int64_t lastTimestampNs_ = -1;
	std::atomic<bool> interrupted_ { false };
	OwnedImage scratch_; // BGR pattern when dst is another format
};

} // namespace moodcam
