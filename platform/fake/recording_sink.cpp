// Recording sink.
#include "platform/fake/recording_sink.hpp"

#include "platform/fake/fake_camera.hpp"

namespace moodcam {

Status RecordingSink::open(const SinkFormat &)
{
	frames_.clear();
	frames_.reserve(capacity_);
	closed_ = false;
	return Status::ok();
}

bool RecordingSink::write(const ImageView &frame) noexcept
{
	const std::int64_t n = writes_.fetch_add(1);
	if (n == failAtWrite_) {
		error_.set("recording sink: scripted failure at write %lld", static_cast<long long>(n));
		return false;
	}
	if (frames_.size() < capacity_) {
		RecordedFrame r;
		r.stamp = frame.format == PixelFormat::Bgr888 ? FakeCamera::stampOf(frame) : 0;
		r.checksum = checksum(frame);
		frames_.push_back(r);
	}
	return true;
}

std::uint64_t RecordingSink::checksum(const ImageView &image) noexcept
{
	std::uint64_t h = 1469598103934665603ull;
	for (int p = 0; p < planeCount(image.format); ++p) {
		const std::size_t rowBytes = minStrideBytes(image.format, image.width, p);
		for (int y = 0; y < planeRows(image.format, image.height, p); ++y) {
			const std::uint8_t *r = image.row(p, y);
			for (std::size_t i = 0; i < rowBytes; ++i) {
				h ^= r[i];
				h *= 1099511628211ull;
			}
		}
	}
	return h;
}

} // namespace moodcam
