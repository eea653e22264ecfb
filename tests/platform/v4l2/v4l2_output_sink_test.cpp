// The V4L2 output sink against an in-memory v4l2loopback node: negotiation, frame bytes and failures.
#include "platform/v4l2/v4l2_output_sink.hpp"

#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <set>
#include <string>
#include <vector>

using namespace moodcam;

namespace {

constexpr std::uint32_t kLoopbackCaps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_READWRITE | V4L2_CAP_STREAMING;

// What one write() call does: fail with error, or take at most maxBytes (0: all of them).
struct WriteStep {
	int error = 0;
	std::size_t maxBytes = 0;
};

struct WriteCall {
	std::size_t asked = 0;
	ssize_t result = 0;
};

// A v4l2loopback output node in memory. Public fields script it and record what the sink did.
class FakeV4l2Kernel final : public V4l2Io
{
public:
	// The node, and what QUERYCAP reports for it.
	std::string devicePath = "/dev/video10";
	bool isV4l2 = true; // false: a regular file, where every ioctl fails with ENOTTY
	std::string driver = "v4l2 loopback";
	std::uint32_t capabilities = kLoopbackCaps | V4L2_CAP_DEVICE_CAPS;
	std::uint32_t deviceCaps = kLoopbackCaps;

	// S_FMT scripts: fail with an errno, or hand back something other than what was asked.
	int setFormatError = 0;
	std::uint32_t forcedWidth = 0, forcedHeight = 0; // 0: the asked size
	std::uint32_t forcedPixelFormat = 0; // 0: the asked format
	std::uint32_t forcedSizeImage = 0; // 0: what the format needs
	// S_PARM script.
	int setParmError = 0;
	// write() script, one step per call; calls past its end take everything.
	std::deque<WriteStep> writeScript;

	// Records.
	int opens = 0;
	int closes = 0;
	int lastOpenFlags = -1;
	int setFormatCalls = 0;
	v4l2_format sentFormat {}; // the S_FMT argument as the sink sent it
	int setParmCalls = 0;
	v4l2_streamparm sentParm {};
	std::vector<WriteCall> writeCalls;
	std::vector<std::uint8_t> written; // every byte the node took, in order

	std::size_t openFds() const { return fds_.size(); }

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
		case VIDIOC_S_FMT:
			return setFormat(*static_cast<v4l2_format *>(arg));
		case VIDIOC_G_FMT:
			return getFormat(*static_cast<v4l2_format *>(arg));
		case VIDIOC_S_PARM:
			return setParm(*static_cast<v4l2_streamparm *>(arg));
		case VIDIOC_G_PARM:
			return getParm(*static_cast<v4l2_streamparm *>(arg));
		default:
			return fail(ENOTTY);
		}
	}

	ssize_t write(int fd, const void *buf, std::size_t n) override
	{
		if (fds_.count(fd) == 0)
			return fail(EBADF);
		WriteStep step;
		if (!writeScript.empty()) {
			step = writeScript.front();
			writeScript.pop_front();
		}
		if (step.error != 0) {
			writeCalls.push_back({ n, -1 });
			return fail(step.error);
		}
		const std::size_t taken = step.maxBytes == 0 ? n : std::min(n, step.maxBytes);
		const auto *bytes = static_cast<const std::uint8_t *>(buf);
		written.insert(written.end(), bytes, bytes + taken);
		writeCalls.push_back({ n, static_cast<ssize_t>(taken) });
		return static_cast<ssize_t>(taken);
	}

	int poll(struct pollfd *, nfds_t, int) override { return fail(ENOSYS); }
	void *mmap(void *, std::size_t, int, int, int, off_t) override
	{
		errno = ENODEV;
		return MAP_FAILED;
	}
	int munmap(void *, std::size_t) override { return fail(EINVAL); }

private:
	static int fail(int error)
	{
		errno = error;
		return -1;
	}

	int queryCap(v4l2_capability &cap) const
	{
		cap = {};
		std::strncpy(reinterpret_cast<char *>(cap.driver), driver.c_str(), sizeof(cap.driver) - 1);
		std::strncpy(reinterpret_cast<char *>(cap.card), "moodcam", sizeof(cap.card) - 1);
		std::strncpy(reinterpret_cast<char *>(cap.bus_info), "platform:v4l2loopback-000", sizeof(cap.bus_info) - 1);
		cap.capabilities = capabilities;
		cap.device_caps = deviceCaps;
		return 0;
	}

	// Like v4l2loopback: the driver computes the row and frame sizes from the format itself.
	int setFormat(v4l2_format &format)
	{
		++setFormatCalls;
		sentFormat = format;
		if (format.type != V4L2_BUF_TYPE_VIDEO_OUTPUT)
			return fail(EINVAL);
		if (setFormatError != 0)
			return fail(setFormatError);
		v4l2_pix_format &pix = format.fmt.pix;
		if (forcedPixelFormat != 0)
			pix.pixelformat = forcedPixelFormat;
		if (pix.pixelformat != V4L2_PIX_FMT_YUYV && pix.pixelformat != V4L2_PIX_FMT_NV12 && pix.pixelformat != V4L2_PIX_FMT_RGB24)
			return fail(EINVAL);
		if (forcedWidth != 0)
			pix.width = forcedWidth;
		if (forcedHeight != 0)
			pix.height = forcedHeight;
		pix.field = V4L2_FIELD_NONE;
		if (pix.pixelformat == V4L2_PIX_FMT_NV12) {
			pix.bytesperline = pix.width;
			pix.sizeimage = pix.width * pix.height * 3 / 2;
		} else {
			pix.bytesperline = pix.width * (pix.pixelformat == V4L2_PIX_FMT_YUYV ? 2 : 3);
			pix.sizeimage = pix.bytesperline * pix.height;
		}
		if (forcedSizeImage != 0)
			pix.sizeimage = forcedSizeImage;
		format_ = format;
		return 0;
	}

	int getFormat(v4l2_format &format) const
	{
		if (format.type != V4L2_BUF_TYPE_VIDEO_OUTPUT)
			return fail(EINVAL);
		format = format_;
		return 0;
	}

	int setParm(v4l2_streamparm &parm)
	{
		++setParmCalls;
		sentParm = parm;
		if (parm.type != V4L2_BUF_TYPE_VIDEO_OUTPUT)
			return fail(EINVAL);
		if (setParmError != 0)
			return fail(setParmError);
		parm.parm.output.capability = V4L2_CAP_TIMEPERFRAME;
		parm_ = parm;
		return 0;
	}

	int getParm(v4l2_streamparm &parm) const
	{
		if (parm.type != V4L2_BUF_TYPE_VIDEO_OUTPUT)
			return fail(EINVAL);
		parm = parm_;
		return 0;
	}

	std::set<int> fds_;
	int nextFd_ = 100;
	v4l2_format format_ = [] {
		v4l2_format f {};
		f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
		f.fmt.pix.width = 640;
		f.fmt.pix.height = 480;
		f.fmt.pix.pixelformat = V4L2_PIX_FMT_YUYV;
		f.fmt.pix.bytesperline = 1280;
		f.fmt.pix.sizeimage = 1280 * 480;
		return f;
	}();
	v4l2_streamparm parm_ {};
};

bool contains(const std::string &text, const std::string &needle) { return text.find(needle) != std::string::npos; }

// A BGR image where every pixel differs from its neighbours, so a shifted or swapped byte shows.
OwnedImage bgrPattern(int width, int height)
{
	OwnedImage image(PixelFormat::Bgr888, width, height);
	for (int y = 0; y < height; ++y) {
		std::uint8_t *row = image.view().row(0, y);
		for (int x = 0; x < width; ++x) {
			row[3 * x + 0] = static_cast<std::uint8_t>(x * 7 + y * 3);
			row[3 * x + 1] = static_cast<std::uint8_t>(200 - x * 2 + y * 5);
			row[3 * x + 2] = static_cast<std::uint8_t>(x * y + 11);
		}
	}
	return image;
}

std::vector<std::uint8_t> converted(const ImageView &src, PixelFormat format)
{
	OwnedImage out(format, src.width, src.height);
	EXPECT_TRUE(convertImage(src, out.view()));
	return out.bytes();
}

std::vector<std::uint8_t> bytesOfCall(const FakeV4l2Kernel &kernel, std::size_t first, std::size_t size)
{
	return { kernel.written.begin() + static_cast<std::ptrdiff_t>(first),
		 kernel.written.begin() + static_cast<std::ptrdiff_t>(first + size) };
}

} // namespace

TEST(V4l2OutputSink, NegotiatesYuyvWithTheFieldsOurConvertersProduce)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 1280, 720, 30.0 });
	ASSERT_TRUE(st.isOk()) << st.message();

	EXPECT_EQ(kernel.lastOpenFlags & O_ACCMODE, O_RDWR);
	ASSERT_EQ(kernel.setFormatCalls, 1);
	const v4l2_format &f = kernel.sentFormat;
	EXPECT_EQ(f.type, V4L2_BUF_TYPE_VIDEO_OUTPUT);
	EXPECT_EQ(f.fmt.pix.width, 1280u);
	EXPECT_EQ(f.fmt.pix.height, 720u);
	EXPECT_EQ(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
	EXPECT_EQ(f.fmt.pix.field, V4L2_FIELD_NONE);
	EXPECT_EQ(f.fmt.pix.bytesperline, 2560u);
	EXPECT_EQ(f.fmt.pix.sizeimage, 2560u * 720u);
	EXPECT_EQ(f.fmt.pix.colorspace, V4L2_COLORSPACE_SMPTE170M);
	EXPECT_EQ(f.fmt.pix.priv, V4L2_PIX_FMT_PRIV_MAGIC);
	EXPECT_EQ(f.fmt.pix.ycbcr_enc, V4L2_YCBCR_ENC_601);
	EXPECT_EQ(f.fmt.pix.quantization, V4L2_QUANTIZATION_LIM_RANGE);

	ASSERT_EQ(kernel.setParmCalls, 1);
	EXPECT_EQ(kernel.sentParm.type, V4L2_BUF_TYPE_VIDEO_OUTPUT);
	EXPECT_EQ(kernel.sentParm.parm.output.timeperframe.numerator, 1u);
	EXPECT_EQ(kernel.sentParm.parm.output.timeperframe.denominator, 30u);

	EXPECT_EQ(sink.frameBytes(), 2560u * 720u);
	EXPECT_TRUE(sink.warning().empty()) << sink.warning();
	EXPECT_EQ(sink.description(), "v4l2 output '/dev/video10' 1280x720 YUYV @30 fps");
	EXPECT_EQ(kernel.openFds(), 1u);
}

TEST(V4l2OutputSink, NegotiatesNv12)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Nv12, kernel);
	const Status st = sink.open({ 640, 480, 25.0 });
	ASSERT_TRUE(st.isOk()) << st.message();
	const v4l2_format &f = kernel.sentFormat;
	EXPECT_EQ(f.type, V4L2_BUF_TYPE_VIDEO_OUTPUT);
	EXPECT_EQ(f.fmt.pix.width, 640u);
	EXPECT_EQ(f.fmt.pix.height, 480u);
	EXPECT_EQ(f.fmt.pix.pixelformat, V4L2_PIX_FMT_NV12);
	EXPECT_EQ(f.fmt.pix.field, V4L2_FIELD_NONE);
	EXPECT_EQ(f.fmt.pix.bytesperline, 640u);
	EXPECT_EQ(f.fmt.pix.sizeimage, 640u * 480u * 3 / 2);
	EXPECT_EQ(f.fmt.pix.colorspace, V4L2_COLORSPACE_SMPTE170M);
	EXPECT_EQ(kernel.sentParm.parm.output.timeperframe.denominator, 25u);
	EXPECT_EQ(sink.frameBytes(), 640u * 480u * 3 / 2);
	EXPECT_EQ(sink.description(), "v4l2 output '/dev/video10' 640x480 NV12 @25 fps");
}

TEST(V4l2OutputSink, SendsNtscRatesAsExactFrameIntervals)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 29.97 }).isOk());
	EXPECT_EQ(kernel.sentParm.parm.output.timeperframe.numerator, 1001u);
	EXPECT_EQ(kernel.sentParm.parm.output.timeperframe.denominator, 30000u);
	EXPECT_TRUE(contains(sink.description(), "@29.97 fps")) << sink.description();
}

TEST(V4l2OutputSink, RefusesANodeThatIsNotAVideoOutput)
{
	FakeV4l2Kernel kernel;
	kernel.driver = "uvcvideo";
	kernel.capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS;
	kernel.deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "'/dev/video10' is not a video output device (is v4l2loopback loaded?)");
	EXPECT_EQ(kernel.setFormatCalls, 0);
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2OutputSink, JudgesTheNodeByItsDeviceCaps)
{
	// The device as a whole can output, this node cannot: refused.
	FakeV4l2Kernel kernel;
	kernel.capabilities = kLoopbackCaps | V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_DEVICE_CAPS;
	kernel.deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
	kernel.driver = "some-isp";
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_TRUE(contains(st.message(), "is not a video output device")) << st.message();

	// An old driver without device_caps: capabilities decide.
	FakeV4l2Kernel old;
	old.capabilities = kLoopbackCaps;
	old.deviceCaps = 0;
	V4l2OutputSink oldSink("/dev/video10", PixelFormat::Yuyv, old);
	const Status oldSt = oldSink.open({ 64, 48, 30 });
	EXPECT_TRUE(oldSt.isOk()) << oldSt.message();
}

TEST(V4l2OutputSink, SaysWhenAnotherProgramFeedsTheLoopbackNode)
{
	FakeV4l2Kernel kernel;
	kernel.deviceCaps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE | V4L2_CAP_STREAMING;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::Unavailable);
	EXPECT_TRUE(contains(st.message(), "another program is already writing to it")) << st.message();
	EXPECT_TRUE(contains(st.message(), "'/dev/video10'")) << st.message();
}

TEST(V4l2OutputSink, RefusesANodeWithoutWriteSupport)
{
	FakeV4l2Kernel kernel;
	kernel.deviceCaps = V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_STREAMING;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "'/dev/video10' does not take frames by write() (no V4L2_CAP_READWRITE)");
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2OutputSink, RefusesADriverAdjustedSize)
{
	FakeV4l2Kernel kernel;
	kernel.forcedHeight = 736;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 1280, 720, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::InvalidArgument);
	EXPECT_TRUE(contains(st.message(), "'/dev/video10' does not take 1280x720 frames")) << st.message();
	EXPECT_TRUE(contains(st.message(), "adjusted the size to 1280x736")) << st.message();
	EXPECT_EQ(kernel.openFds(), 0u);
	EXPECT_FALSE(sink.write(bgrPattern(1280, 720).view()));
}

TEST(V4l2OutputSink, RefusesASubstitutedFormatOrAShortFrameSize)
{
	FakeV4l2Kernel swapped;
	swapped.forcedPixelFormat = V4L2_PIX_FMT_RGB24;
	V4l2OutputSink a("/dev/video10", PixelFormat::Nv12, swapped);
	const Status sa = a.open({ 64, 48, 30 });
	ASSERT_FALSE(sa.isOk());
	EXPECT_TRUE(contains(sa.message(), "does not take NV12 frames (the driver offered RGB3)")) << sa.message();

	FakeV4l2Kernel shortFrame;
	shortFrame.forcedSizeImage = 64 * 48; // half of a YUYV frame
	V4l2OutputSink b("/dev/video10", PixelFormat::Yuyv, shortFrame);
	const Status sb = b.open({ 64, 48, 30 });
	ASSERT_FALSE(sb.isOk());
	EXPECT_TRUE(contains(sb.message(), "frames of 3072 bytes")) << sb.message();
	EXPECT_TRUE(contains(sb.message(), "such a frame is 6144 bytes")) << sb.message();
}

TEST(V4l2OutputSink, ReportsARejectedFormatWithTheIoctlAndDevice)
{
	FakeV4l2Kernel kernel;
	kernel.setFormatError = EINVAL;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "VIDIOC_S_FMT on /dev/video10: Invalid argument");
	EXPECT_EQ(kernel.openFds(), 0u);
}

TEST(V4l2OutputSink, NamesAMissingDevice)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video99", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.code(), StatusCode::NotFound);
	EXPECT_EQ(st.message(), "open on /dev/video99: No such file or directory (is v4l2loopback loaded?)");
	EXPECT_EQ(kernel.opens, 0);
}

TEST(V4l2OutputSink, NamesANodeThatIsNotV4l2)
{
	FakeV4l2Kernel kernel;
	kernel.isV4l2 = false;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_FALSE(st.isOk());
	EXPECT_EQ(st.message(), "VIDIOC_QUERYCAP on /dev/video10: Inappropriate ioctl for device ('/dev/video10' is not a V4L2 device)");
}

TEST(V4l2OutputSink, RefusesBadSinkFormatsBeforeTouchingTheDevice)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink yuyv("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status odd = yuyv.open({ 63, 48, 30 });
	EXPECT_TRUE(contains(odd.message(), "63x48 is not a valid YUYV frame size")) << odd.message();
	const Status noRate = yuyv.open({ 64, 48, 0 });
	EXPECT_TRUE(contains(noRate.message(), "frame rate 0 fps")) << noRate.message();
	V4l2OutputSink nv12("/dev/video10", PixelFormat::Nv12, kernel);
	const Status oddRows = nv12.open({ 64, 47, 30 });
	EXPECT_TRUE(contains(oddRows.message(), "width and height must be even")) << oddRows.message();
	V4l2OutputSink rgb("/dev/video10", PixelFormat::Rgb888, kernel);
	const Status st = rgb.open({ 64, 48, 30 });
	EXPECT_TRUE(contains(st.message(), "must be yuyv or nv12, not rgb888")) << st.message();
	EXPECT_EQ(kernel.opens, 0);
}

TEST(V4l2OutputSink, ARejectedFrameRateIsOnlyAWarning)
{
	FakeV4l2Kernel kernel;
	kernel.setParmError = EINVAL;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	const Status st = sink.open({ 64, 48, 30 });
	ASSERT_TRUE(st.isOk()) << st.message();
	EXPECT_EQ(kernel.setParmCalls, 1);
	EXPECT_EQ(sink.warning(), "VIDIOC_S_PARM on /dev/video10: Invalid argument: frame rate not set");
	EXPECT_TRUE(contains(sink.description(), "64x48 YUYV @30 fps (VIDIOC_S_PARM on /dev/video10")) << sink.description();
	EXPECT_TRUE(sink.write(bgrPattern(64, 48).view())) << sink.lastError();
}

TEST(V4l2OutputSink, WritesWholeYuyvFramesConvertedFromBgr)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	const OwnedImage first = bgrPattern(64, 48);
	const OwnedImage second = bgrPattern(48, 64);
	OwnedImage secondCropped(PixelFormat::Bgr888, 64, 48);
	std::copy(second.bytes().begin(), second.bytes().begin() + 64 * 48 * 3, secondCropped.data());

	ASSERT_TRUE(sink.write(first.view())) << sink.lastError();
	ASSERT_TRUE(sink.write(secondCropped.view())) << sink.lastError();
	ASSERT_EQ(kernel.writeCalls.size(), 2u);
	EXPECT_EQ(kernel.writeCalls[0].asked, 64u * 48u * 2u);
	EXPECT_EQ(kernel.writeCalls[1].asked, 64u * 48u * 2u);
	ASSERT_EQ(kernel.written.size(), 2u * 64u * 48u * 2u);
	EXPECT_EQ(bytesOfCall(kernel, 0, 6144), converted(first.view(), PixelFormat::Yuyv));
	EXPECT_EQ(bytesOfCall(kernel, 6144, 6144), converted(secondCropped.view(), PixelFormat::Yuyv));
	EXPECT_EQ(sink.framesWritten(), 2);
	EXPECT_EQ(sink.framesDropped(), 0);
}

TEST(V4l2OutputSink, WritesNv12FramesFromBgrAndYuyvSources)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Nv12, kernel);
	ASSERT_TRUE(sink.open({ 32, 16, 30 }).isOk());
	const OwnedImage bgr = bgrPattern(32, 16);
	OwnedImage yuyv(PixelFormat::Yuyv, 32, 16);
	ASSERT_TRUE(convertImage(bgr.view(), yuyv.view()));

	ASSERT_TRUE(sink.write(bgr.view())) << sink.lastError();
	ASSERT_TRUE(sink.write(yuyv.view())) << sink.lastError();
	ASSERT_EQ(kernel.writeCalls.size(), 2u);
	EXPECT_EQ(kernel.writeCalls[0].asked, 32u * 16u * 3u / 2u);
	ASSERT_EQ(kernel.written.size(), 2u * 768u);
	EXPECT_EQ(bytesOfCall(kernel, 0, 768), converted(bgr.view(), PixelFormat::Nv12));
	EXPECT_EQ(bytesOfCall(kernel, 768, 768), converted(yuyv.view(), PixelFormat::Nv12));
}

TEST(V4l2OutputSink, RefusesAWrongSizeFrameNamingBothSizes)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	EXPECT_FALSE(sink.write(bgrPattern(32, 24).view()));
	EXPECT_STREQ(sink.lastError(), "v4l2 output '/dev/video10': frame is 32x24, the device takes 64x48");
	EXPECT_TRUE(kernel.writeCalls.empty());
	EXPECT_FALSE(sink.write(ImageView {}));
	EXPECT_TRUE(kernel.writeCalls.empty());
}

TEST(V4l2OutputSink, CompletesShortWrites)
{
	FakeV4l2Kernel kernel;
	kernel.writeScript = { { 0, 1000 }, { 0, 3 }, { 0, 0 } };
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	const OwnedImage frame = bgrPattern(64, 48);
	ASSERT_TRUE(sink.write(frame.view())) << sink.lastError();
	ASSERT_EQ(kernel.writeCalls.size(), 3u);
	EXPECT_EQ(kernel.writeCalls[0].asked, 6144u);
	EXPECT_EQ(kernel.writeCalls[1].asked, 5144u);
	EXPECT_EQ(kernel.writeCalls[2].asked, 5141u);
	EXPECT_EQ(kernel.written, converted(frame.view(), PixelFormat::Yuyv));
	EXPECT_EQ(sink.framesWritten(), 1);
}

TEST(V4l2OutputSink, CountsEagainAsADroppedFrame)
{
	FakeV4l2Kernel kernel;
	kernel.writeScript = { { EAGAIN, 0 } };
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	const OwnedImage frame = bgrPattern(64, 48);
	EXPECT_FALSE(sink.write(frame.view()));
	EXPECT_EQ(sink.framesDropped(), 1);
	EXPECT_EQ(sink.framesWritten(), 0);
	EXPECT_STREQ(sink.lastError(), "write on /dev/video10: frame dropped after 0 of 6144 bytes, the device is busy (EAGAIN)");
	// The next frame goes through.
	EXPECT_TRUE(sink.write(frame.view())) << sink.lastError();
	EXPECT_EQ(sink.framesWritten(), 1);
	EXPECT_EQ(kernel.written.size(), 6144u);
}

TEST(V4l2OutputSink, ReportsAWriteErrorWithTheDevice)
{
	FakeV4l2Kernel kernel;
	kernel.writeScript = { { 0, 100 }, { EIO, 0 } };
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	EXPECT_FALSE(sink.write(bgrPattern(64, 48).view()));
	EXPECT_STREQ(sink.lastError(), "write on /dev/video10: Input/output error");
	EXPECT_EQ(sink.framesDropped(), 0);
	EXPECT_EQ(sink.framesWritten(), 0);
	EXPECT_EQ(kernel.writeCalls.size(), 2u);
}

TEST(V4l2OutputSink, RepeatLastRewritesTheLastFrameBytes)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	const OwnedImage frame = bgrPattern(64, 48);
	ASSERT_TRUE(sink.write(frame.view()));
	// A refused frame leaves the last good one in place.
	EXPECT_FALSE(sink.write(bgrPattern(32, 24).view()));
	ASSERT_TRUE(sink.repeatLast()) << sink.lastError();
	ASSERT_TRUE(sink.repeatLast()) << sink.lastError();
	ASSERT_EQ(kernel.writeCalls.size(), 3u);
	const std::vector<std::uint8_t> expected = converted(frame.view(), PixelFormat::Yuyv);
	EXPECT_EQ(bytesOfCall(kernel, 0, 6144), expected);
	EXPECT_EQ(bytesOfCall(kernel, 6144, 6144), expected);
	EXPECT_EQ(bytesOfCall(kernel, 12288, 6144), expected);
	EXPECT_EQ(sink.framesWritten(), 3);
}

TEST(V4l2OutputSink, RepeatLastBeforeAnyFrameSendsBlack)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink yuyv("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(yuyv.open({ 4, 2, 30 }).isOk());
	ASSERT_TRUE(yuyv.repeatLast()) << yuyv.lastError();
	EXPECT_EQ(kernel.written, (std::vector<std::uint8_t> { 16, 128, 16, 128, 16, 128, 16, 128, 16, 128, 16, 128, 16, 128, 16, 128 }));
	ASSERT_TRUE(yuyv.close().isOk());

	kernel.written.clear();
	V4l2OutputSink nv12("/dev/video10", PixelFormat::Nv12, kernel);
	ASSERT_TRUE(nv12.open({ 4, 2, 30 }).isOk());
	ASSERT_TRUE(nv12.repeatLast()) << nv12.lastError();
	EXPECT_EQ(kernel.written, (std::vector<std::uint8_t> { 16, 16, 16, 16, 16, 16, 16, 16, 128, 128, 128, 128 }));
}

TEST(V4l2OutputSink, CloseIsSafeTwiceAndClosesTheNodeOnce)
{
	FakeV4l2Kernel kernel;
	{
		V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
		ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
		EXPECT_TRUE(sink.close().isOk());
		EXPECT_TRUE(sink.close().isOk());
		EXPECT_EQ(kernel.closes, 1);
		EXPECT_EQ(kernel.openFds(), 0u);
		EXPECT_FALSE(sink.write(bgrPattern(64, 48).view()));
		EXPECT_STREQ(sink.lastError(), "v4l2 output '/dev/video10': not open");
		EXPECT_FALSE(sink.repeatLast());
		EXPECT_TRUE(kernel.writeCalls.empty());
		EXPECT_EQ(sink.description(), "v4l2 output '/dev/video10' YUYV (not open)");
	}
	EXPECT_EQ(kernel.closes, 1); // the destructor found nothing left to close
}

TEST(V4l2OutputSink, OpeningAgainReplacesTheNode)
{
	FakeV4l2Kernel kernel;
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv, kernel);
	ASSERT_TRUE(sink.open({ 64, 48, 30 }).isOk());
	ASSERT_TRUE(sink.open({ 32, 16, 15 }).isOk());
	EXPECT_EQ(kernel.opens, 2);
	EXPECT_EQ(kernel.closes, 1);
	EXPECT_EQ(kernel.openFds(), 1u);
	ASSERT_TRUE(sink.write(bgrPattern(32, 16).view())) << sink.lastError();
	EXPECT_EQ(kernel.written.size(), 32u * 16u * 2u);
}

TEST(V4l2Io, UniqueFdClosesOnceThroughTheLayer)
{
	FakeV4l2Kernel kernel;
	{
		UniqueFd a(kernel, kernel.open("/dev/video10", O_RDWR));
		ASSERT_TRUE(a.isValid());
		UniqueFd b(std::move(a));
		EXPECT_FALSE(a.isValid());
		EXPECT_TRUE(b.isValid());
		UniqueFd c;
		c = std::move(b);
		EXPECT_EQ(kernel.closes, 0);
		EXPECT_EQ(kernel.openFds(), 1u);
	}
	EXPECT_EQ(kernel.closes, 1);
	EXPECT_EQ(kernel.openFds(), 0u);
	UniqueFd none(kernel, -1);
	EXPECT_EQ(none.reset(), 0);
	EXPECT_EQ(kernel.closes, 1);
}

TEST(V4l2Io, FormatsErrorsWithOperationDeviceAndReason)
{
	EXPECT_EQ(v4l2ErrorText("VIDIOC_S_FMT", "/dev/video10", EINVAL), "VIDIOC_S_FMT on /dev/video10: Invalid argument");
	const Status busy = v4l2Status("VIDIOC_S_FMT", "/dev/video10", EBUSY, "another reader holds the format");
	EXPECT_EQ(busy.code(), StatusCode::Unavailable);
	EXPECT_EQ(busy.message(), "VIDIOC_S_FMT on /dev/video10: Device or resource busy (another reader holds the format)");
	ErrorText text;
	setV4l2Error(text, "write", "/dev/video10", EIO);
	EXPECT_STREQ(text.c_str(), "write on /dev/video10: Input/output error");
	EXPECT_EQ(fourccText(V4L2_PIX_FMT_YUYV), "YUYV");
	EXPECT_EQ(fourccText(0x01020304), "????");
}

// The real layer on a regular file: V4L2 ioctls fail with ENOTTY, write() works.
TEST(V4l2Io, SystemLayerOnARegularFile)
{
	char path[] = "/tmp/moodcam_v4l2_io_XXXXXX";
	const int tmp = ::mkstemp(path);
	ASSERT_GE(tmp, 0);
	::close(tmp);
	V4l2Io &io = systemV4l2Io();
	{
		UniqueFd fd(io, io.open(path, O_RDWR | O_CLOEXEC));
		ASSERT_TRUE(fd.isValid());
		v4l2_capability cap {};
		EXPECT_EQ(io.ioctl(fd.get(), VIDIOC_QUERYCAP, &cap), -1);
		const int error = errno;
		EXPECT_TRUE(error == ENOTTY || error == ENOSYS) << error; // ENOSYS under qemu-user
		EXPECT_EQ(io.write(fd.get(), "abcd", 4), 4);
		EXPECT_EQ(fd.reset(), 0);
		EXPECT_FALSE(fd.isValid());
	}
	V4l2OutputSink sink(path, PixelFormat::Yuyv);
	const Status st = sink.open({ 64, 48, 30 });
	EXPECT_EQ(st.message().rfind(std::string("VIDIOC_QUERYCAP on ") + path + ": ", 0), 0u) << st.message();
	EXPECT_NE(st.message().find(std::string("('") + path + "' is not a V4L2 device)"), std::string::npos) << st.message();
	::unlink(path);
}
