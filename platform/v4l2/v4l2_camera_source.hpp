// A USB webcam through V4L2 streaming capture: YUYV or MJPEG into mmap'd buffers, converted into the loop's slots.
#pragma once

#include "platform/api/camera_source.hpp"
#include "platform/v4l2/v4l2_io.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

struct v4l2_pix_format;

namespace moodcam {

class V4l2CameraSource final : public CameraSource
{
public:
	static constexpr int kBufferCount = 4; // asked of REQBUFS; the driver may grant more or fewer
	static constexpr int kReadTimeoutMs = 200; // a read() with no frame for this long returns Timeout
	static constexpr int kPollSliceMs = 20; // how soon a blocked read() notices interrupt()

	// fps is what S_PARM asks for; a camera that will not run at it only earns a warning(). io must
	// outlive the source.
	V4l2CameraSource(std::string devicePath, int width, int height, double fps, V4l2Io &io = systemV4l2Io());
	~V4l2CameraSource() override;
	V4l2CameraSource(const V4l2CameraSource &) = delete;
	V4l2CameraSource &operator=(const V4l2CameraSource &) = delete;

	// Checks the node is a streaming capture device, negotiates YUYV (else MJPEG) at the asked size
	// (or, where it gives neither at that size, the nearest size it does give: info() says which),
	// maps the buffers and starts streaming. Opening again closes the node first, and clears an
	// earlier interrupt().
	Status open() override;
	const SourceInfo &info() const noexcept override { return info_; }
	// Waits up to kReadTimeoutMs for a frame and converts it into dst (info()'s size, any format).
	// Timeout: nothing came; End: interrupt() was called; Error: see lastError(). Every dequeued
	// buffer goes back to the driver, whatever the result. Allocation-free for YUYV.
	ReadResult read(const ImageView &dst) noexcept override;
	// The driver's CLOCK_MONOTONIC capture time of the last frame, or -1 if it gives none.
	std::int64_t lastTimestampNs() const noexcept override { return lastTimestampNs_; }
	const char *lastError() const noexcept override { return error_.c_str(); }
	// Safe from any thread; stays in force (reads return End) until the next open().
	void interrupt() noexcept override { interrupted_.store(true, std::memory_order_relaxed); }

	// Stops streaming, unmaps and frees the buffers, closes the node. Safe to call twice.
	void close() noexcept;
	bool isOpen() const noexcept { return fd_.isValid(); }
	// Something open() could not set but did not fail for (a driver that ignores the frame rate).
	const std::string &warning() const noexcept { return warning_; }
	// The negotiated V4L2 fourcc (V4L2_PIX_FMT_YUYV or _MJPEG), 0 when not open.
	std::uint32_t deviceFourcc() const noexcept { return fourcc_; }
	// Buffers the driver granted and we mapped.
	int bufferCount() const noexcept { return static_cast<int>(buffers_.size()); }

private:
	// One mmap'd driver buffer, unmapped through the layer that mapped it.
	class MappedBuffer
	{
	public:
		MappedBuffer(V4l2Io &io, void *data, std::size_t length) noexcept : io_(&io), data_(data), length_(length) {}
		~MappedBuffer() { reset(); }
		MappedBuffer(const MappedBuffer &) = delete;
		MappedBuffer &operator=(const MappedBuffer &) = delete;
		MappedBuffer(MappedBuffer &&other) noexcept
			: io_(other.io_), data_(std::exchange(other.data_, nullptr)), length_(std::exchange(other.length_, 0))
		{}
		MappedBuffer &operator=(MappedBuffer &&other) noexcept
		{
			if (this != &other) {
				reset();
				io_ = other.io_;
				data_ = std::exchange(other.data_, nullptr);
				length_ = std::exchange(other.length_, 0);
			}
			return *this;
		}

		std::uint8_t *data() const noexcept { return static_cast<std::uint8_t *>(data_); }
		std::size_t length() const noexcept { return length_; }
		void reset() noexcept
		{
			if (data_ != nullptr)
				(void)io_->munmap(std::exchange(data_, nullptr), std::exchange(length_, 0));
		}

	private:
		V4l2Io *io_;
		void *data_;
		std::size_t length_;
	};
	struct MjpegDecoder; // OpenCV stays out of this header

	Status start();
	Status negotiateFormat();
	// S_FMT of fourcc at width x height; given is the driver's answer.
	Status setFormat(std::uint32_t fourcc, std::uint32_t width, std::uint32_t height, v4l2_pix_format &given);
	// Settles on a format the driver answered with: its size, and a YUYV layout we can read.
	Status takeFormat(std::uint32_t fourcc, const v4l2_pix_format &given);
	void setFrameRate();
	Status mapBuffers();
	// Converts buffer index (bytes of it in use) into dst; false with error_ set.
	bool deliver(std::uint32_t index, std::uint32_t bytesUsed, const ImageView &dst) noexcept;
	bool requeue(std::uint32_t index) noexcept;
	void setIoctlError(const char *operation, int error) noexcept;

	std::string path_;
	int wantWidth_;
	int wantHeight_;
	double wantFps_;
	V4l2Io &io_;
	UniqueFd fd_; // declared before the buffers: they are unmapped before it closes
	std::vector<MappedBuffer> buffers_;
	bool buffersRequested_ = false;
	bool streaming_ = false;
	std::uint32_t fourcc_ = 0;
	int width_ = 0; // the size the driver settled on: the asked one, or the nearest it gives
	int height_ = 0;
	std::size_t stride_ = 0; // YUYV bytes per row as the driver lays them out
	std::size_t frameBytes_ = 0; // YUYV: bytes a whole frame needs in a buffer
	double fps_ = 0.0; // the rate the camera runs at, as far as it says
	std::unique_ptr<MjpegDecoder> mjpeg_;
	SourceInfo info_;
	std::string warning_;
	ErrorText error_;
	std::int64_t lastTimestampNs_ = -1;
	std::atomic<bool> interrupted_ { false };
};

} // namespace moodcam
