// The V4L2 output sink: frames for a v4l2loopback node, which a video call then opens as a camera.
#pragma once

#include "platform/api/video_sink.hpp"
#include "platform/v4l2/v4l2_io.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace moodcam {

class V4l2OutputSink final : public VideoSink
{
public:
	// deviceFormat is what the node carries: PixelFormat::Yuyv or PixelFormat::Nv12 (open() refuses
	// anything else). io must outlive the sink.
	V4l2OutputSink(std::string devicePath, PixelFormat deviceFormat, V4l2Io &io = systemV4l2Io());
	~V4l2OutputSink() override;
	V4l2OutputSink(const V4l2OutputSink &) = delete;
	V4l2OutputSink &operator=(const V4l2OutputSink &) = delete;

	// Checks the node is a write()-able video output, sets the format and frame rate, and allocates
	// the frame buffer. Opening again closes the node first.
	Status open(const SinkFormat &format) override;
	// Converts frame (any pixel format, the opened size) and writes it whole. Allocation-free.
	bool write(const ImageView &frame) noexcept override;
	// Writes the last frame again (black before the first), so consumers keep a steady cadence
	// while the pipeline stalls. Call from the thread that calls write(). Allocation-free.
	bool repeatLast() noexcept;
	const char *lastError() const noexcept override { return error_.c_str(); }
	Status close() override;
	// "v4l2 output '/dev/video10' 1280x720 YUYV @30 fps", plus the warning if there is one.
	std::string description() const override;

	// Something open() could not set but did not fail for (a driver that rejects the frame rate).
	const std::string &warning() const noexcept { return warning_; }
	// Bytes of each write: the driver's sizeimage.
	std::size_t frameBytes() const noexcept { return frameBytes_; }
	std::int64_t framesWritten() const noexcept { return framesWritten_; }
	// Frames the device would not take (EAGAIN); lastError() says so.
	std::int64_t framesDropped() const noexcept { return framesDropped_; }

private:
	bool writeBuffer() noexcept;
	void fillBlack() noexcept;

	std::string path_;
	PixelFormat deviceFormat_;
	V4l2Io &io_;
	UniqueFd fd_;
	std::vector<std::uint8_t> buffer_;
	ImageView view_;
	std::size_t frameBytes_ = 0;
	int width_ = 0;
	int height_ = 0;
	double fps_ = 0.0;
	std::string warning_;
	ErrorText error_;
	std::int64_t framesWritten_ = 0;
	std::int64_t framesDropped_ = 0;
};

} // namespace moodcam
