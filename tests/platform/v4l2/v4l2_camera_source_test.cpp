// The V4L2 camera source against an in-memory webcam node: negotiation, buffer cycling, frames and faults.
#include "platform/v4l2/v4l2_camera_source.hpp"

#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <new>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace moodcam;

namespace {

constexpr std::uint32_t kWebcamCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;

struct FrameSize {
	std::uint32_t width = 0;
	std::uint32_t height = 0;
};

// One entry of ENUM_FMT, with what ENUM_FRAMESIZES says for it.
struct FormatOffer {
	std::uint32_t fourcc = 0;
	std::vector<FrameSize> sizes; // discrete sizes
	bool stepwise = false; // sizes[0] to sizes[1] instead
};

// What one DQBUF does: fail with error, or fill the oldest queued buffer with bytes.
struct FrameStep {
	int error = 0;
	std::vector<std::uint8_t> bytes;
	std::int64_t timestampUs = 0;
	std::uint32_t flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
};

// A webcam capture node in memory. Public fields script it and record what the source did.
class FakeCaptureKernel final : public V4l2Io
{
public:
	// The node, and what QUERYCAP reports for it.
	std::string devicePath = "/dev/video0";
	bool isV4l2 = true; // false: a regular file, where every ioctl fails with ENOTTY
	std::string driver = "uvcvideo";
	std::string card = "HD Webcam";
	std::uint32_t capabilities = kWebcamCaps | V4L2_CAP_META_CAPTURE | V4L2_CAP_DEVICE_CAPS;
	std::uint32_t deviceCaps = kWebcamCaps;

	// ENUM_FMT and ENUM_FRAMESIZES; S_FMT picks the nearest listed size, as UVC does.
	std::vector<FormatOffer> formats = {
		{ V4L2_PIX_FMT_YUYV, { { 1280, 720 }, { 640, 480 }, { 32, 16 } }, false },
		{ V4L2_PIX_FMT_MJPEG, { { 1920, 1080 }, { 1280, 720 }, { 64, 48 } }, false },
	};
	bool canListSizes = true; // false: ENUM_FRAMESIZES fails with ENOTTY
	FrameSize forcedSize; // S_FMT answers this size whatever was asked (0: off)
	std::uint32_t extraStrideBytes = 0; // YUYV row padding
	int setFormatError = 0;
	int setParmError = 0;
	bool canSetRate = true; // S_PARM reports V4L2_CAP_TIMEPERFRAME
	v4l2_fract grantedInterval { 0, 0 }; // S_PARM answers this interval (0/0: the asked one)
	std::uint32_t grantedBuffers = 0; // REQBUFS grants this many (0: as asked)
	int streamOnError = 0;
	std::deque<FrameStep> frames;
	bool pollBlocks = true; // a poll with nothing ready sleeps its timeout, like the kernel

	// Records.
	int opens = 0;
	int closes = 0;
	int lastOpenFlags = -1;
	std::vector<v4l2_format> setFormats; // S_FMT arguments as the source sent them
	int setParmCalls = 0;
	v4l2_streamparm sentParm {};
	std::vector<std::uint32_t> reqbufsCounts;
	int buffersFreed = 0; // REQBUFS 0 calls that freed the buffers
	bool freedWhileMapped = false; // REQBUFS 0 came while a buffer was mapped (older kernels: EBUSY)
	int streamOns = 0;
	int streamOffs = 0;
	int mmaps = 0;
	int munmaps = 0;
	int lastMmapProt = -1;
	int pollCalls = 0;
	std::vector<std::uint32_t> queuedIndices; // every QBUF, in order
	std::vector<std::uint32_t> dequeuedIndices; // every successful DQBUF, in order

	std::size_t openFds() const { return fds_.size(); }
	std::size_t buffersQueued() const { return queue_.size(); }
	std::size_t buffersMapped() const
	{
		return static_cast<std::size_t>(std::count_if(buffers_.begin(), buffers_.end(), [](const Buffer &b) { return b.mapped; }));
	}
	bool streaming() const { return streaming_; }

	int open(const char *path, int flags) override
	{
		if (devicePath != path)
			return fail(ENOENT);
		++opens;
		lastOpenFlags = flags;
		const int fd = nextFd_++;
		fds_.insert(fd);
		return fd;
	}

	int close(int fd) override
	{
		if (fds_.erase(fd) == 0)
			return fail(EBADF);
		++closes;
		return 0;
	}

	int ioctl(int fd, unsigned long request, void *arg) override
	{
		if (fds_.count(fd) == 0)
			return fail(EBADF);
		if (!isV4l2)
			return fail(ENOTTY);
		switch (request) {
		case VIDIOC_QUERYCAP:
			return queryCap(*static_cast<v4l2_capability *>(arg));
		case VIDIOC_ENUM_FMT:
			return enumFormat(*static_cast<v4l2_fmtdesc *>(arg));
		case VIDIOC_ENUM_FRAMESIZES:
			return enumFrameSizes(*static_cast<v4l2_frmsizeenum *>(arg));
		case VIDIOC_S_FMT:
			return setFormat(*static_cast<v4l2_format *>(arg));
		case VIDIOC_S_PARM:
			return setParm(*static_cast<v4l2_streamparm *>(arg));
		case VIDIOC_REQBUFS:
			return requestBuffers(*static_cast<v4l2_requestbuffers *>(arg));
		case VIDIOC_QUERYBUF:
			return queryBuffer(*static_cast<v4l2_buffer *>(arg));
		case VIDIOC_QBUF:
			return queueBuffer(*static_cast<v4l2_buffer *>(arg));
		case VIDIOC_DQBUF:
			return dequeueBuffer(*static_cast<v4l2_buffer *>(arg));
		case VIDIOC_STREAMON:
			return streamOn(*static_cast<int *>(arg));
		case VIDIOC_STREAMOFF:
			return streamOff(*static_cast<int *>(arg));
		default:
			return fail(ENOTTY);
		}
	}

	ssize_t write(int, const void *, std::size_t) override { return fail(EINVAL); }

	int poll(struct pollfd *fds, nfds_t n, int timeoutMs) override
	{
		++pollCalls;
		if (n != 1 || fds_.count(fds[0].fd) == 0)
			return fail(EINVAL);
		fds[0].revents = 0;
		if (frameReady()) {
			fds[0].revents = POLLIN | POLLRDNORM;
			return 1;
		}
		if (pollBlocks)
			std::this_thread::sleep_for(std::chrono::milliseconds(timeoutMs));
		return 0;
	}

	void *mmap(void *, std::size_t length, int prot, int flags, int fd, off_t offset) override
	{
		if (fds_.count(fd) == 0 || !(flags & MAP_SHARED))
			return mapFailed(EINVAL);
		for (Buffer &b : buffers_) {
			if (b.offset != static_cast<std::uint32_t>(offset))
				continue;
			if (length > b.memory.size() || b.mapped)
				return mapFailed(EINVAL);
			b.mapped = true;
			++mmaps;
			lastMmapProt = prot;
			return b.memory.data();
		}
		return mapFailed(EINVAL);
	}

	int munmap(void *addr, std::size_t length) override
	{
		for (Buffer &b : buffers_) {
			if (b.mapped && b.memory.data() == addr && b.memory.size() == length) {
				b.mapped = false;
				++munmaps;
				return 0;
			}
		}
		return fail(EINVAL);
	}

private:
	struct Buffer {
		std::vector<std::uint8_t> memory;
		std::uint32_t offset = 0;
		bool mapped = false;
		bool queued = false;
	};

	static int fail(int error)
	{
		errno = error;
		return -1;
	}
	static void *mapFailed(int error)
	{
		errno = error;
		return MAP_FAILED;
	}

	bool frameReady() const { return streaming_ && !frames.empty() && (frames.front().error != 0 || !queue_.empty()); }

	const FormatOffer *offerFor(std::uint32_t fourcc) const
	{
		for (const FormatOffer &f : formats)
			if (f.fourcc == fourcc)
				return &f;
		return nullptr;
	}

	int queryCap(v4l2_capability &cap) const
	{
		cap = {};
		std::strncpy(reinterpret_cast<char *>(cap.driver), driver.c_str(), sizeof(cap.driver) - 1);
		std::strncpy(reinterpret_cast<char *>(cap.card), card.c_str(), sizeof(cap.card) - 1);
		std::strncpy(reinterpret_cast<char *>(cap.bus_info), "usb-0000:01:00.0-1.2", sizeof(cap.bus_info) - 1);
		cap.capabilities = capabilities;
		cap.device_caps = deviceCaps;
		return 0;
	}

	int enumFormat(v4l2_fmtdesc &desc) const
	{
		if (desc.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || desc.index >= formats.size())
			return fail(EINVAL);
		desc.pixelformat = formats[desc.index].fourcc;
		std::strncpy(reinterpret_cast<char *>(desc.description), "some format", sizeof(desc.description) - 1);
		return 0;
	}

	int enumFrameSizes(v4l2_frmsizeenum &size) const
	{
		if (!canListSizes)
			return fail(ENOTTY);
		const FormatOffer *offer = offerFor(size.pixel_format);
		if (offer == nullptr)
			return fail(EINVAL);
		if (offer->stepwise) {
			if (size.index != 0)
				return fail(EINVAL);
			size.type = V4L2_FRMSIZE_TYPE_STEPWISE;
			size.stepwise = {
				offer->sizes[0].width, offer->sizes[1].width, 2, offer->sizes[0].height, offer->sizes[1].height, 2
			};
			return 0;
		}
		if (size.index >= offer->sizes.size())
			return fail(EINVAL);
		size.type = V4L2_FRMSIZE_TYPE_DISCRETE;
		size.discrete = { offer->sizes[size.index].width, offer->sizes[size.index].height };
		return 0;
	}

	// Like UVC: an unknown format becomes the first one, a size the nearest one offered.
	int setFormat(v4l2_format &format)
	{
		setFormats.push_back(format);
		if (format.type != V4L2_BUF_TYPE_VIDEO_CAPTURE)
			return fail(EINVAL);
		if (setFormatError != 0)
			return fail(setFormatError);
		if (!buffers_.empty())
			return fail(EBUSY);
		v4l2_pix_format &pix = format.fmt.pix;
		const FormatOffer *offer = offerFor(pix.pixelformat);
		if (offer == nullptr)
			offer = &formats.at(0);
		pix.pixelformat = offer->fourcc;
		if (!offer->stepwise) {
			FrameSize best = offer->sizes.at(0);
			auto distance = [&](const FrameSize &s) {
				return std::labs(long(s.width) - long(pix.width)) + std::labs(long(s.height) - long(pix.height));
			};
			for (const FrameSize &s : offer->sizes)
				if (distance(s) < distance(best))
					best = s;
			pix.width = best.width;
			pix.height = best.height;
		}
		if (forcedSize.width != 0) {
			pix.width = forcedSize.width;
			pix.height = forcedSize.height;
		}
		pix.field = V4L2_FIELD_NONE;
		if (pix.pixelformat == V4L2_PIX_FMT_YUYV) {
			pix.bytesperline = pix.width * 2 + extraStrideBytes;
			pix.sizeimage = pix.bytesperline * pix.height;
		} else {
			pix.bytesperline = 0;
			pix.sizeimage = pix.width * pix.height * 2; // room for the largest compressed frame
		}
		sizeImage_ = pix.sizeimage;
		return 0;
	}

	int setParm(v4l2_streamparm &parm)
	{
		++setParmCalls;
		sentParm = parm;
		if (parm.type != V4L2_BUF_TYPE_VIDEO_CAPTURE)
			return fail(EINVAL);
		if (setParmError != 0)
			return fail(setParmError);
		parm.parm.capture.capability = canSetRate ? V4L2_CAP_TIMEPERFRAME : 0;
		if (grantedInterval.denominator != 0)
			parm.parm.capture.timeperframe = grantedInterval;
		return 0;
	}

	int requestBuffers(v4l2_requestbuffers &request)
	{
		reqbufsCounts.push_back(request.count);
		if (request.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || request.memory != V4L2_MEMORY_MMAP)
			return fail(EINVAL);
		if (streaming_)
			return fail(EBUSY);
		if (request.count == 0) {
			if (buffersMapped() > 0) {
				freedWhileMapped = true;
				return fail(EBUSY);
			}
			buffers_.clear();
			queue_.clear();
			++buffersFreed;
			return 0;
		}
		if (!buffers_.empty())
			return fail(EBUSY);
		const std::uint32_t count = grantedBuffers != 0 ? grantedBuffers : request.count;
		buffers_.resize(count);
		queue_.reserve(count);
		for (std::uint32_t i = 0; i < count; ++i) {
			buffers_[i].memory.assign(sizeImage_, 0);
			buffers_[i].offset = i * 0x100000;
		}
		request.count = count;
		return 0;
	}

	int queryBuffer(v4l2_buffer &buffer) const
	{
		if (buffer.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || buffer.index >= buffers_.size())
			return fail(EINVAL);
		const Buffer &b = buffers_[buffer.index];
		buffer.memory = V4L2_MEMORY_MMAP;
		buffer.length = static_cast<std::uint32_t>(b.memory.size());
		buffer.m.offset = b.offset;
		buffer.flags = (b.mapped ? V4L2_BUF_FLAG_MAPPED : 0) | (b.queued ? V4L2_BUF_FLAG_QUEUED : 0);
		return 0;
	}

	int queueBuffer(const v4l2_buffer &buffer)
	{
		if (buffer.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || buffer.memory != V4L2_MEMORY_MMAP || buffer.index >= buffers_.size())
			return fail(EINVAL);
		Buffer &b = buffers_[buffer.index];
		if (b.queued)
			return fail(EINVAL);
		b.queued = true;
		queue_.push_back(buffer.index);
		queuedIndices.push_back(buffer.index);
		return 0;
	}

	int dequeueBuffer(v4l2_buffer &buffer)
	{
		if (buffer.type != V4L2_BUF_TYPE_VIDEO_CAPTURE || buffer.memory != V4L2_MEMORY_MMAP || !streaming_)
			return fail(EINVAL);
		if (frames.empty())
			return fail(EAGAIN);
		if (frames.front().error != 0) {
			const int error = frames.front().error;
			frames.pop_front();
			return fail(error);
		}
		if (queue_.empty())
			return fail(EAGAIN);
		const std::uint32_t index = queue_.front();
		queue_.erase(queue_.begin());
		Buffer &b = buffers_[index];
		b.queued = false;
		const FrameStep &step = frames.front();
		const std::size_t n = std::min(step.bytes.size(), b.memory.size());
		std::copy(step.bytes.begin(), step.bytes.begin() + static_cast<std::ptrdiff_t>(n), b.memory.begin());
		buffer.index = index;
		buffer.bytesused = static_cast<std::uint32_t>(n);
		buffer.length = static_cast<std::uint32_t>(b.memory.size());
		buffer.flags = step.flags | V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE;
		buffer.timestamp.tv_sec = step.timestampUs / 1'000'000;
		buffer.timestamp.tv_usec = step.timestampUs % 1'000'000;
		buffer.sequence = sequence_++;
		buffer.field = V4L2_FIELD_NONE;
		frames.pop_front();
		dequeuedIndices.push_back(index);
		return 0;
	}

	int streamOn(int type)
	{
		if (type != V4L2_BUF_TYPE_VIDEO_CAPTURE || buffers_.empty())
			return fail(EINVAL);
		if (streamOnError != 0)
			return fail(streamOnError);
		streaming_ = true;
		++streamOns;
		return 0;
	}

	// Takes every buffer back from the queue, as the kernel does.
	int streamOff(int type)
	{
		if (type != V4L2_BUF_TYPE_VIDEO_CAPTURE)
			return fail(EINVAL);
		streaming_ = false;
		for (Buffer &b : buffers_)
			b.queued = false;
		queue_.clear();
		++streamOffs;
		return 0;
	}

	std::set<int> fds_;
	int nextFd_ = 100;
	std::vector<Buffer> buffers_;
	std::vector<std::uint32_t> queue_; // oldest first; reserved per REQBUFS, so QBUF never allocates
	std::size_t sizeImage_ = 0;
	bool streaming_ = false;
	std::uint32_t sequence_ = 0;
};

bool contains(const std::string &text, const std::string &needle) { return text.find(needle) != std::string::npos; }

// YUYV bytes where neighbouring samples differ, rows padded with 0xEE so a stride mistake shows.
std::vector<std::uint8_t> yuyvPattern(int width, int height, std::size_t stride, int seed)
{
	std::vector<std::uint8_t> bytes(stride * static_cast<std::size_t>(height), 0xee);
	for (int y = 0; y < height; ++y)
		for (int i = 0; i < 2 * width; ++i)
			bytes[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(i)] =
				static_cast<std::uint8_t>(16 + (i * 13 + y * 7 + seed * 31) % 220);
	return bytes;
}

OwnedImage bgrFromYuyv(std::vector<std::uint8_t> &bytes, int width, int height, std::size_t stride)
{
	ImageView src;
	src.planes[0] = bytes.data();
	src.strides[0] = stride;
	src.width = width;
	src.height = height;
	src.format = PixelFormat::Yuyv;
	OwnedImage out(PixelFormat::Bgr888, width, height);
	EXPECT_TRUE(convertImage(src, out.view()));
	return out;
}

// A smooth picture (JPEG keeps it well) whose blue and red differ, so a channel swap shows.
OwnedImage smoothBgr(int width, int height)
{
	OwnedImage image(PixelFormat::Bgr888, width, height);
	for (int y = 0; y < height; ++y) {
		std::uint8_t *row = image.view().row(0, y);
		for (int x = 0; x < width; ++x) {
			row[3 * x + 0] = static_cast<std::uint8_t>(40 + 3 * x);
			row[3 * x + 1] = static_cast<std::uint8_t>(60 + 2 * y);
			row[3 * x + 2] = static_cast<std::uint8_t>(220 - 2 * x - y);
		}
	}
	return image;
}

std::vector<std::uint8_t> jpegOf(const OwnedImage &bgr)
{
	const ImageView &v = bgr.view();
	const cv::Mat mat(v.height, v.width, CV_8UC3, v.planes[0], v.strides[0]);
	std::vector<std::uint8_t> jpeg;
	EXPECT_TRUE(cv::imencode(".jpg", mat, jpeg, { cv::IMWRITE_JPEG_QUALITY, 95 }));
	return jpeg;
}

double meanAbsDifference(const std::vector<std::uint8_t> &a, const std::vector<std::uint8_t> &b)
{
	EXPECT_EQ(a.size(), b.size());
	double sum = 0.0;
	for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
		sum += std::abs(int(a[i]) - int(b[i]));
	return a.empty() ? 1e9 : sum / static_cast<double>(a.size());
}

FrameStep frameOf(std::vector<std::uint8_t> bytes, std::int64_t timestampUs = 0)
{
	FrameStep step;
	step.bytes = std::move(bytes);
	step.timestampUs = timestampUs;
	return step;
}

FrameStep failureOf(int error)
{
	FrameStep step;
	step.error = error;
	return step;
}

// A small YUYV webcam whose frames tests script.
FakeCaptureKernel smallYuyvCamera()
{
	FakeCaptureKernel kernel;
	kernel.pollBlocks = false;
	return kernel;
}

} // namespace

TEST(V4l2CameraSource, NegotiatesYuyvAndStartsStreaming)
{
	FakeCaptureKernel kernel;
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();

	EXPECT_EQ(kernel.lastOpenFlags & O_ACCMODE, O_RDWR);
	EXPECT_TRUE(kernel.lastOpenFlags & O_NONBLOCK);
	ASSERT_EQ(kernel.setFormats.size(), 1u);
	const v4l2_pix_format &asked = kernel.setFormats[0].fmt.pix;
	EXPECT_EQ(kernel.setFormats[0].type, V4L2_BUF_TYPE_VIDEO_CAPTURE);
	EXPECT_EQ(asked.pixelformat, V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(asked.width, 1280u);
	EXPECT_EQ(asked.height, 720u);
	EXPECT_EQ(asked.field, V4L2_FIELD_NONE);

	ASSERT_EQ(kernel.setParmCalls, 1);
	EXPECT_EQ(kernel.sentParm.type, V4L2_BUF_TYPE_VIDEO_CAPTURE);
	EXPECT_EQ(kernel.sentParm.parm.capture.timeperframe.numerator, 1u);
	EXPECT_EQ(kernel.sentParm.parm.capture.timeperframe.denominator, 30u);

	EXPECT_EQ(kernel.reqbufsCounts, (std::vector<std::uint32_t> { 4 }));
	EXPECT_EQ(kernel.mmaps, 4);
	EXPECT_TRUE(kernel.lastMmapProt & PROT_READ);
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(kernel.streamOns, 1);
	EXPECT_TRUE(kernel.streaming());
	EXPECT_EQ(camera.bufferCount(), 4);
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_YUYV);

	const SourceInfo &info = camera.info();
	EXPECT_EQ(info.width, 1280);
	EXPECT_EQ(info.height, 720);
	EXPECT_DOUBLE_EQ(info.fps, 30.0);
	EXPECT_TRUE(info.live);
	EXPECT_EQ(info.frameCount, -1);
	EXPECT_EQ(info.description, "v4l2 camera '/dev/video0' 1280x720 YUYV @30 fps");
	EXPECT_TRUE(camera.warning().empty()) << camera.warning();
	EXPECT_EQ(kernel.openFds(), 1u);
}

TEST(V4l2CameraSource, PrefersYuyvWhereverTheDriverListsIt)
{
	FakeCaptureKernel kernel;
	std::swap(kernel.formats[0], kernel.formats[1]); // MJPEG first
	V4l2CameraSource camera("/dev/video0", 640, 480, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	ASSERT_EQ(kernel.setFormats.size(), 1u);
	EXPECT_EQ(kernel.setFormats[0].fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_YUYV);
}

TEST(V4l2CameraSource, FallsBackToMjpegWithoutYuyv)
{
	FakeCaptureKernel kernel;
	kernel.formats = { { V4L2_PIX_FMT_H264, { { 1280, 720 } }, false }, { V4L2_PIX_FMT_MJPEG, { { 1280, 720 } }, false } };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();
	ASSERT_EQ(kernel.setFormats.size(), 1u);
	EXPECT_EQ(kernel.setFormats[0].fmt.pix.pixelformat, V4L2_PIX_FMT_MJPEG);
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_MJPEG);
	EXPECT_EQ(camera.info().description, "v4l2 camera '/dev/video0' 1280x720 MJPG @30 fps");
}

TEST(V4l2CameraSource, FallsBackToMjpegWhenYuyvCannotGiveTheSize)
{
	FakeCaptureKernel kernel;
	kernel.formats = { { V4L2_PIX_FMT_YUYV, { { 640, 480 } }, false },
			   { V4L2_PIX_FMT_MJPEG, { { 1920, 1080 }, { 1280, 720 } }, false } };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();
	ASSERT_EQ(kernel.setFormats.size(), 2u);
	EXPECT_EQ(kernel.setFormats[0].fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(kernel.setFormats[1].fmt.pix.pixelformat, V4L2_PIX_FMT_MJPEG);
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_MJPEG);
}

TEST(V4l2CameraSource, TakesTheNearestSizeWhenTheAskedOneIsNotOffered)
{
	// A 4:3 webcam asked for 720p: it gives its own size, and info() says so (the pipeline fits it).
	FakeCaptureKernel kernel;
	kernel.formats = { { V4L2_PIX_FMT_YUYV, { { 640, 480 } }, false } };
	std::vector<std::uint8_t> pattern = yuyvPattern(640, 480, 1280, 4);
	kernel.frames = { frameOf(pattern) };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();
	ASSERT_EQ(kernel.setFormats.size(), 2u); // the asked size, then the one the driver proposed
	EXPECT_EQ(kernel.setFormats[0].fmt.pix.width, 1280u);
	EXPECT_EQ(kernel.setFormats[1].fmt.pix.width, 640u);
	EXPECT_EQ(kernel.setFormats[1].fmt.pix.height, 480u);
	EXPECT_EQ(camera.info().width, 640);
	EXPECT_EQ(camera.info().height, 480);
	EXPECT_EQ(camera.info().description, "v4l2 camera '/dev/video0' 640x480 YUYV @30 fps");
	OwnedImage bgr(PixelFormat::Bgr888, 640, 480);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_EQ(bgr.bytes(), bgrFromYuyv(pattern, 640, 480, 1280).bytes());
}

TEST(V4l2CameraSource, PrefersANearestSizeThatCoversTheAskedOne)
{
	// YUYV offers only less than asked; MJPEG offers more: the larger is taken, so nothing is scaled up.
	FakeCaptureKernel kernel;
	kernel.formats = { { V4L2_PIX_FMT_YUYV, { { 640, 480 } }, false }, { V4L2_PIX_FMT_MJPEG, { { 1280, 960 }, { 640, 480 } }, false } };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_MJPEG);
	EXPECT_EQ(camera.info().width, 1280);
	EXPECT_EQ(camera.info().height, 960);
	ASSERT_EQ(kernel.setFormats.size(), 3u);
	EXPECT_EQ(kernel.setFormats[2].fmt.pix.pixelformat, V4L2_PIX_FMT_MJPEG);
}

TEST(V4l2CameraSource, RefusesWhenNeitherFormatExists)
{
	FakeCaptureKernel kernel;
	kernel.formats = {
		{ V4L2_PIX_FMT_H264, { { 1280, 720 }, { 640, 480 } }, false },
		{ V4L2_PIX_FMT_GREY, { { 160, 120 }, { 1920, 1080 } }, true },
	};
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "camera '/dev/video0' cannot give 1280x720 YUYV or MJPEG; it offers 1280x720 H264, 640x480 H264, 160x120 "
				"to 1920x1080 GREY");
	EXPECT_TRUE(kernel.setFormats.empty());
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2CameraSource, TakesADriverAdjustedSize)
{
	FakeCaptureKernel kernel;
	kernel.forcedSize = { 1280, 736 };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_TRUE(st.isOk()) << st.message();
	EXPECT_EQ(kernel.setFormats.size(), 3u); // YUYV, MJPEG, then YUYV at the driver's size
	EXPECT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(camera.info().height, 736);
}

TEST(V4l2CameraSource, RefusesSizesItCannotUseWithWhatTheCameraOffers)
{
	// Past the largest side, and where the driver cannot list its sizes: the message has its proposals.
	FakeCaptureKernel kernel;
	kernel.canListSizes = false;
	kernel.forcedSize = { 9000, 9000 };
	kernel.formats = { { V4L2_PIX_FMT_YUYV, { { 640, 480 } }, false }, { V4L2_PIX_FMT_H264, { { 1280, 720 } }, false } };
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::InvalidArgument);
	EXPECT_EQ(st.message(), "camera '/dev/video0' cannot give 1280x720 YUYV or MJPEG; it offers 9000x9000 YUYV, H264");
	EXPECT_TRUE(kernel.reqbufsCounts.empty());
	EXPECT_EQ(kernel.openFds(), 0u);
	EXPECT_FALSE(camera.isOpen());
}

TEST(V4l2CameraSource, NamesAMissingDevice)
{
	FakeCaptureKernel kernel;
	V4l2CameraSource camera("/dev/video7", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::NotFound);
	EXPECT_EQ(st.message(), "open on /dev/video7: No such file or directory (is the camera plugged in?)");
	EXPECT_EQ(kernel.opens, 0);
}

TEST(V4l2CameraSource, NamesANodeThatIsNotACaptureDevice)
{
	// The UVC metadata node: the device as a whole captures, this node does not.
	FakeCaptureKernel meta;
	meta.deviceCaps = V4L2_CAP_META_CAPTURE | V4L2_CAP_STREAMING;
	V4l2CameraSource a("/dev/video0", 1280, 720, 30.0, meta);
	const Status sa = a.open();
	ASSERT_FALSE(sa.isOk());
	EXPECT_EQ(sa.code(), StatusCode::InvalidArgument);
	EXPECT_TRUE(contains(sa.message(), "camera '/dev/video0' (uvcvideo 'HD Webcam') is not a video capture device")) << sa.message();
	EXPECT_TRUE(contains(sa.message(), "carries only metadata")) << sa.message();
	EXPECT_TRUE(meta.setFormats.empty());
	EXPECT_EQ(meta.openFds(), 0u);

	FakeCaptureKernel output;
	output.driver = "v4l2 loopback";
	output.capabilities = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_READWRITE;
	V4l2CameraSource b("/dev/video0", 1280, 720, 30.0, output);
	const Status sb = b.open();
	ASSERT_FALSE(sb.isOk());
	EXPECT_TRUE(contains(sb.message(),
			     "camera '/dev/video0' (v4l2 loopback 'HD Webcam') is not a video capture device (it is a video output"))
		<< sb.message();

	// An old driver without device_caps: capabilities decide.
	FakeCaptureKernel old;
	old.capabilities = kWebcamCaps;
	old.deviceCaps = 0;
	V4l2CameraSource c("/dev/video0", 1280, 720, 30.0, old);
	const Status sc = c.open();
	EXPECT_TRUE(sc.isOk()) << sc.message();
}

TEST(V4l2CameraSource, RefusesANodeThatCannotStream)
{
	FakeCaptureKernel kernel;
	kernel.deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "camera '/dev/video0' (uvcvideo 'HD Webcam') cannot stream frames (no V4L2_CAP_STREAMING)");
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2CameraSource, NamesANodeThatIsNotV4l2)
{
	FakeCaptureKernel kernel;
	kernel.isV4l2 = false;
	V4l2CameraSource camera("/dev/video0", 1280, 720, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "VIDIOC_QUERYCAP on /dev/video0: Inappropriate ioctl for device ('/dev/video0' is not a V4L2 device)");
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2CameraSource, RefusesBadSettingsBeforeTouchingTheDevice)
{
	FakeCaptureKernel kernel;
	V4l2CameraSource noRate("/dev/video0", 1280, 720, 0.0, kernel);
	EXPECT_EQ(noRate.open().message(), "camera '/dev/video0': frame rate 0 fps is not in (0, 1000]");
	V4l2CameraSource noSize("/dev/video0", 0, 720, 30.0, kernel);
	EXPECT_EQ(noSize.open().message(), "camera '/dev/video0': size 0x720 is not in 1x1..8192x8192");
	EXPECT_EQ(kernel.opens, 0);
}

TEST(V4l2CameraSource, ARefusedFrameRateIsOnlyAWarning)
{
	FakeCaptureKernel refused;
	refused.setParmError = EINVAL;
	V4l2CameraSource a("/dev/video0", 1280, 720, 30.0, refused);
	const Status sa = a.open();
	ASSERT_TRUE(sa.isOk()) << sa.message();
	EXPECT_EQ(a.warning(), "VIDIOC_S_PARM on /dev/video0: Invalid argument: frame rate not set");
	EXPECT_DOUBLE_EQ(a.info().fps, 30.0);
	EXPECT_TRUE(contains(a.info().description, "@30 fps (VIDIOC_S_PARM on /dev/video0")) << a.info().description;
	EXPECT_EQ(refused.streamOns, 1);

	FakeCaptureKernel slower;
	slower.grantedInterval = { 1, 15 };
	V4l2CameraSource b("/dev/video0", 1280, 720, 30.0, slower);
	ASSERT_TRUE(b.open().isOk());
	EXPECT_EQ(b.warning(), "camera '/dev/video0' runs at 15 fps, not 30");
	EXPECT_DOUBLE_EQ(b.info().fps, 15.0);

	FakeCaptureKernel fixed;
	fixed.canSetRate = false;
	V4l2CameraSource c("/dev/video0", 1280, 720, 30.0, fixed);
	ASSERT_TRUE(c.open().isOk());
	EXPECT_EQ(c.warning(), "camera '/dev/video0' cannot set its frame rate; it runs at its own pace");
}

TEST(V4l2CameraSource, SendsNtscRatesAsExactFrameIntervals)
{
	FakeCaptureKernel kernel;
	V4l2CameraSource camera("/dev/video0", 1280, 720, 29.97, kernel);
	ASSERT_TRUE(camera.open().isOk());
	EXPECT_EQ(kernel.sentParm.parm.capture.timeperframe.numerator, 1001u);
	EXPECT_EQ(kernel.sentParm.parm.capture.timeperframe.denominator, 30000u);
	EXPECT_TRUE(camera.warning().empty()) << camera.warning();
	EXPECT_EQ(camera.info().description, "v4l2 camera '/dev/video0' 1280x720 YUYV @29.97 fps");
}

TEST(V4l2CameraSource, CyclesAllBuffersAndRequeuesEveryOne)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	for (int i = 0; i < 20; ++i)
		kernel.frames.push_back(frameOf(yuyvPattern(32, 16, 64, i)));
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage dst(PixelFormat::Bgr888, 32, 16);
	for (int i = 0; i < 20; ++i) {
		ASSERT_EQ(camera.read(dst.view()), ReadResult::Frame) << "frame " << i << ": " << camera.lastError();
		EXPECT_EQ(kernel.buffersQueued(), 4u) << "after frame " << i;
	}
	ASSERT_EQ(kernel.dequeuedIndices.size(), 20u);
	std::map<std::uint32_t, int> uses;
	for (std::size_t i = 0; i < kernel.dequeuedIndices.size(); ++i) {
		EXPECT_EQ(kernel.dequeuedIndices[i], i % 4) << "frame " << i;
		++uses[kernel.dequeuedIndices[i]];
	}
	EXPECT_EQ(uses, (std::map<std::uint32_t, int> { { 0, 5 }, { 1, 5 }, { 2, 5 }, { 3, 5 } }));
	// The first four QBUFs start the stream; every later one gives back the buffer just read.
	ASSERT_EQ(kernel.queuedIndices.size(), 24u);
	EXPECT_EQ(std::vector<std::uint32_t>(kernel.queuedIndices.begin() + 4, kernel.queuedIndices.end()), kernel.dequeuedIndices);
}

TEST(V4l2CameraSource, ConvertsYuyvFramesLikeConvertImage)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	std::vector<std::uint8_t> first = yuyvPattern(32, 16, 64, 1);
	std::vector<std::uint8_t> second = yuyvPattern(32, 16, 64, 2);
	kernel.frames = { frameOf(first), frameOf(second) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_EQ(bgr.bytes(), bgrFromYuyv(first, 32, 16, 64).bytes());
	// A YUYV slot gets the bytes unchanged.
	OwnedImage yuyv(PixelFormat::Yuyv, 32, 16);
	ASSERT_EQ(camera.read(yuyv.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_EQ(yuyv.bytes(), second);
}

TEST(V4l2CameraSource, HonoursTheDriversRowPadding)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.extraStrideBytes = 32;
	std::vector<std::uint8_t> padded = yuyvPattern(32, 16, 96, 3);
	kernel.frames = { frameOf(padded) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_EQ(bgr.bytes(), bgrFromYuyv(padded, 32, 16, 96).bytes());
}

TEST(V4l2CameraSource, DecodesMjpegFrames)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.formats = { { V4L2_PIX_FMT_MJPEG, { { 64, 48 } }, false } };
	const OwnedImage picture = smoothBgr(64, 48);
	const std::vector<std::uint8_t> jpeg = jpegOf(picture);
	kernel.frames = { frameOf(jpeg), frameOf(jpeg) };
	V4l2CameraSource camera("/dev/video0", 64, 48, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	ASSERT_EQ(camera.deviceFourcc(), V4L2_PIX_FMT_MJPEG);

	OwnedImage bgr(PixelFormat::Bgr888, 64, 48);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_LT(meanAbsDifference(bgr.bytes(), picture.bytes()), 3.0);

	// Another slot format goes through the decoder's own image and a conversion.
	OwnedImage rgb(PixelFormat::Rgb888, 64, 48);
	ASSERT_EQ(camera.read(rgb.view()), ReadResult::Frame) << camera.lastError();
	OwnedImage backToBgr(PixelFormat::Bgr888, 64, 48);
	ASSERT_TRUE(convertImage(rgb.view(), backToBgr.view()));
	EXPECT_LT(meanAbsDifference(backToBgr.bytes(), picture.bytes()), 3.0);
	EXPECT_EQ(kernel.buffersQueued(), 4u);
}

TEST(V4l2CameraSource, ACorruptMjpegFrameIsAnErrorAndItsBufferIsRequeued)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.formats = { { V4L2_PIX_FMT_MJPEG, { { 64, 48 } }, false } };
	const OwnedImage picture = smoothBgr(64, 48);
	std::vector<std::uint8_t> truncated = jpegOf(picture);
	truncated.resize(20); // the headers begin, the picture never comes
	std::vector<std::uint8_t> garbage(500);
	for (std::size_t i = 0; i < garbage.size(); ++i)
		garbage[i] = static_cast<std::uint8_t>(i * 37 + 5);
	kernel.frames = { frameOf(garbage), frameOf(truncated), frameOf(jpegOf(smoothBgr(32, 24))), frameOf(jpegOf(picture)) };
	V4l2CameraSource camera("/dev/video0", 64, 48, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());

	OwnedImage bgr(PixelFormat::Bgr888, 64, 48);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_TRUE(contains(camera.lastError(), "camera '/dev/video0' sent a corrupt MJPEG frame")) << camera.lastError();
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(kernel.queuedIndices.size(), 5u);

	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_TRUE(contains(camera.lastError(), "camera '/dev/video0' sent a corrupt MJPEG frame")) << camera.lastError();
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(kernel.queuedIndices.size(), 6u);

	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0' sent a 32x24 MJPEG frame, 64x48 was negotiated");
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(kernel.queuedIndices.size(), 7u);

	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_LT(meanAbsDifference(bgr.bytes(), picture.bytes()), 3.0);
}

TEST(V4l2CameraSource, RefusesDamagedAndShortFramesButRequeuesThem)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	FrameStep damaged = frameOf(yuyvPattern(32, 16, 64, 1));
	damaged.flags |= V4L2_BUF_FLAG_ERROR;
	std::vector<std::uint8_t> shortFrame = yuyvPattern(32, 16, 64, 2);
	shortFrame.resize(1000);
	kernel.frames = { damaged, frameOf(shortFrame), frameOf(yuyvPattern(32, 16, 64, 3)) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);

	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0' delivered a damaged frame (V4L2_BUF_FLAG_ERROR)");
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0' delivered a short frame: 1000 of 1024 bytes");
	EXPECT_EQ(kernel.buffersQueued(), 4u);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
}

TEST(V4l2CameraSource, PassesDriverTimestampsThrough)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.frames = { frameOf(yuyvPattern(32, 16, 64, 1), 12'345'678), frameOf(yuyvPattern(32, 16, 64, 2), 12'379'011) };
	FrameStep copied = frameOf(yuyvPattern(32, 16, 64, 3), 99'000'000);
	copied.flags = V4L2_BUF_FLAG_TIMESTAMP_COPY;
	kernel.frames.push_back(copied);
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	EXPECT_EQ(camera.lastTimestampNs(), -1);
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame);
	EXPECT_EQ(camera.lastTimestampNs(), 12'345'678'000);
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame);
	EXPECT_EQ(camera.lastTimestampNs(), 12'379'011'000);
	// Not the monotonic clock: the loop stamps the frame itself.
	ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame);
	EXPECT_EQ(camera.lastTimestampNs(), -1);
}

TEST(V4l2CameraSource, EagainIsATimeout)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.frames = { failureOf(EAGAIN), frameOf(yuyvPattern(32, 16, 64, 1)) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Timeout);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
}

TEST(V4l2CameraSource, AnIdleCameraTimesOutAfterTheReadTimeout)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Timeout);
	EXPECT_EQ(kernel.pollCalls, V4l2CameraSource::kReadTimeoutMs / V4l2CameraSource::kPollSliceMs);
	EXPECT_TRUE(kernel.dequeuedIndices.empty());
}

TEST(V4l2CameraSource, AnUnpluggedCameraIsAnErrorNamingIt)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.frames = { failureOf(ENODEV), failureOf(EIO) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0' was unplugged (VIDIOC_DQBUF: No such device)");
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0' was unplugged or stopped working (VIDIOC_DQBUF: Input/output error)");
}

TEST(V4l2CameraSource, RefusesAWrongSizeDestinationWithoutLosingAFrame)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.frames = { frameOf(yuyvPattern(32, 16, 64, 1)) };
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage small(PixelFormat::Bgr888, 16, 8);
	EXPECT_EQ(camera.read(small.view()), ReadResult::Error);
	EXPECT_STREQ(camera.lastError(), "camera '/dev/video0': destination is 16x8, frames are 32x16");
	EXPECT_TRUE(kernel.dequeuedIndices.empty());
	OwnedImage right(PixelFormat::Bgr888, 32, 16);
	EXPECT_EQ(camera.read(right.view()), ReadResult::Frame) << camera.lastError();
}

TEST(V4l2CameraSource, InterruptUnblocksARead)
{
	FakeCaptureKernel kernel; // polls block for their whole timeout; no frame ever comes
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	std::atomic<bool> started { false };
	ReadResult result = ReadResult::Frame;
	std::chrono::steady_clock::time_point returned;
	std::thread reader([&] {
		started.store(true);
		result = camera.read(bgr.view());
		returned = std::chrono::steady_clock::now();
	});
	while (!started.load())
		std::this_thread::yield();
	std::this_thread::sleep_for(std::chrono::milliseconds(50));
	const auto interruptedAt = std::chrono::steady_clock::now();
	camera.interrupt();
	reader.join();
	EXPECT_EQ(result, ReadResult::End); // a Timeout would mean the read sat out its 200 ms
	EXPECT_LT(std::chrono::duration_cast<std::chrono::milliseconds>(returned - interruptedAt).count(), 100);

	// It stays in force without polling, until the next open().
	const int polls = kernel.pollCalls;
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::End);
	EXPECT_EQ(kernel.pollCalls, polls);
	ASSERT_TRUE(camera.open().isOk());
	kernel.frames = { frameOf(yuyvPattern(32, 16, 64, 1)) };
	EXPECT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
}

TEST(V4l2CameraSource, CloseReleasesEverythingInOrder)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.frames = { frameOf(yuyvPattern(32, 16, 64, 1)) };
	{
		V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
		ASSERT_TRUE(camera.open().isOk());
		OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
		ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame);
		camera.close();
		EXPECT_EQ(kernel.streamOffs, 1);
		EXPECT_EQ(kernel.munmaps, 4);
		EXPECT_EQ(kernel.buffersMapped(), 0u);
		EXPECT_EQ(kernel.reqbufsCounts, (std::vector<std::uint32_t> { 4, 0 }));
		EXPECT_EQ(kernel.buffersFreed, 1);
		EXPECT_FALSE(kernel.freedWhileMapped);
		EXPECT_EQ(kernel.closes, 1);
		EXPECT_EQ(kernel.openFds(), 0u);
		EXPECT_FALSE(camera.isOpen());
		EXPECT_EQ(camera.read(bgr.view()), ReadResult::Error);
		EXPECT_STREQ(camera.lastError(), "camera '/dev/video0': not open");
		camera.close();
	}
	// Neither the second close() nor the destructor found anything left.
	EXPECT_EQ(kernel.streamOffs, 1);
	EXPECT_EQ(kernel.munmaps, 4);
	EXPECT_EQ(kernel.closes, 1);
}

TEST(V4l2CameraSource, DestructionReleasesEverything)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	{
		V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
		ASSERT_TRUE(camera.open().isOk());
		ASSERT_EQ(kernel.buffersMapped(), 4u);
	}
	EXPECT_EQ(kernel.streamOffs, 1);
	EXPECT_FALSE(kernel.streaming());
	EXPECT_EQ(kernel.munmaps, 4);
	EXPECT_EQ(kernel.buffersFreed, 1);
	EXPECT_FALSE(kernel.freedWhileMapped);
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2CameraSource, AFailedStartReleasesWhatItTook)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.streamOnError = ENOSPC;
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	const Status st = camera.open();
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(),
		  "VIDIOC_STREAMON on /dev/video0: No space left on device (too little USB bandwidth; try a smaller size or MJPEG)");
	EXPECT_EQ(kernel.mmaps, 4);
	EXPECT_EQ(kernel.munmaps, 4);
	EXPECT_EQ(kernel.buffersFreed, 1);
	EXPECT_EQ(kernel.streamOffs, 0); // it never streamed
	EXPECT_EQ(kernel.openFds(), 0u);
	EXPECT_FALSE(camera.isOpen());
}

TEST(V4l2CameraSource, UsesTheBuffersTheDriverGrants)
{
	FakeCaptureKernel kernel = smallYuyvCamera();
	kernel.grantedBuffers = 2;
	for (int i = 0; i < 6; ++i)
		kernel.frames.push_back(frameOf(yuyvPattern(32, 16, 64, i)));
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	EXPECT_EQ(camera.bufferCount(), 2);
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	for (int i = 0; i < 6; ++i)
		ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();
	EXPECT_EQ(kernel.dequeuedIndices, (std::vector<std::uint32_t> { 0, 1, 0, 1, 0, 1 }));
}

TEST(V4l2CameraSource, YuyvReadsDoNotAllocate)
{
	constexpr int kWarmUp = 8;
	constexpr int kMeasured = 200;
	FakeCaptureKernel kernel = smallYuyvCamera();
	for (int i = 0; i < kWarmUp + kMeasured; ++i)
		kernel.frames.push_back(frameOf(yuyvPattern(32, 16, 64, i)));
	kernel.queuedIndices.reserve(1000); // the fake's own records must not count
	kernel.dequeuedIndices.reserve(1000);
	V4l2CameraSource camera("/dev/video0", 32, 16, 30.0, kernel);
	ASSERT_TRUE(camera.open().isOk());
	OwnedImage bgr(PixelFormat::Bgr888, 32, 16);
	OwnedImage nv12(PixelFormat::Nv12, 32, 16);
	for (int i = 0; i < kWarmUp; ++i)
		ASSERT_EQ(camera.read(bgr.view()), ReadResult::Frame) << camera.lastError();

	int frames = 0;
	const long before = test::allocationCount();
	for (int i = 0; i < kMeasured; ++i)
		frames += camera.read(i % 2 ? bgr.view() : nv12.view()) == ReadResult::Frame;
	const long allocations = test::allocationCount() - before;
	EXPECT_EQ(frames, kMeasured) << camera.lastError();
	EXPECT_EQ(allocations, 0);
}
