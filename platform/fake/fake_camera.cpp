// Fake camera: deterministic pattern frames at a steady cadence, with scripted faults.
#include "platform/fake/fake_camera.hpp"

#include "core/base/color_convert.hpp"

#include <string>

namespace moodcam {

FakeCamera::FakeCamera(FakeCameraScript script, Clock *clock) : script_(std::move(script)), clock_(clock) {}

Status FakeCamera::open()
{
	if (script_.failOpen)
		return unavailable("fake camera: not connected");
	if (script_.width < 16 || script_.height < 2 || script_.width % 2 || script_.height % 2)
		return invalidArgument("fake camera: size " + std::to_string(script_.width) + "x" + std::to_string(script_.height) +
				       " must be even and at least 16x2");
	if (!(script_.fps > 0 && script_.fps <= 10000))
		return invalidArgument("fake camera: fps " + std::to_string(script_.fps) + " must be in (0, 10000]");
	if (script_.live && !clock_)
		return internalError("fake camera: a live camera needs a clock");
	info_.width = script_.width;
	info_.height = script_.height;
	info_.fps = script_.fps;
	info_.live = script_.live;
	info_.frameCount = script_.frames;
	info_.description =
		"test pattern " + std::to_string(script_.width) + "x" + std::to_string(script_.height) + (script_.live ? " live" : "");
	scratch_ = OwnedImage(PixelFormat::Bgr888, script_.width, script_.height);
	nextDueNs_ = clock_ ? clock_->nowNs() : 0;
	return Status::ok();
}

ReadResult FakeCamera::read(const ImageView &dst) noexcept
{
	const std::int64_t call = reads_++;
	if (interrupted_.load())
		return ReadResult::End;
	if (script_.frames >= 0 && delivered_.load() >= script_.frames)
		return ReadResult::End;
	if (script_.live) {
		// A sensor exposes on its own schedule: a late read gets a frame that is already old.
		clock_->sleepUntilNs(nextDueNs_);
		lastTimestampNs_ = nextDueNs_;
		nextDueNs_ += static_cast<std::int64_t>(1e9 / script_.fps);
	}
	for (const auto &fault : script_.faults) {
		if (fault.atRead == call) {
			if (fault.result == ReadResult::Error)
				error_.set("fake camera: scripted error at read %lld", static_cast<long long>(call));
			return fault.result;
		}
	}
	if (dst.width != info_.width || dst.height != info_.height) {
		error_.set("fake camera: destination is %dx%d, frames are %dx%d", dst.width, dst.height, info_.width, info_.height);
		return ReadResult::Error;
	}
	const std::uint64_t n = static_cast<std::uint64_t>(delivered_.load());
	if (dst.format == PixelFormat::Bgr888) {
		drawPattern(dst, n);
	} else {
		drawPattern(scratch_.view(), n);
		convertImage(scratch_.view(), dst);
	}
	delivered_.fetch_add(1);
	return ReadResult::Frame;
}

void FakeCamera::drawPattern(const ImageView &dst, std::uint64_t n) noexcept
{
	for (int y = 0; y < dst.height; ++y) {
		std::uint8_t *p = dst.row(0, y);
		for (int x = 0; x < dst.width; ++x, p += 3) {
			p[0] = static_cast<std::uint8_t>(x + n);
			p[1] = static_cast<std::uint8_t>(y + 2 * n);
			p[2] = static_cast<std::uint8_t>((x ^ y) + 3 * n);
		}
	}
	// Frame number, one byte per pixel (all three channels), least significant first.
	std::uint8_t *p = dst.row(0, 0);
	for (int i = 0; i < 8; ++i, p += 3)
		p[0] = p[1] = p[2] = static_cast<std::uint8_t>(n >> (8 * i));
}

std::uint64_t FakeCamera::stampOf(const ImageView &bgr) noexcept
{
	std::uint64_t n = 0;
	const std::uint8_t *p = bgr.row(0, 0);
	for (int i = 0; i < 8; ++i, p += 3)
		n |= static_cast<std::uint64_t>(p[1]) << (8 * i);
	return n;
}

} // namespace moodcam
