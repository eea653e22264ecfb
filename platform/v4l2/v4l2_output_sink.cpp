// Negotiates YUYV or NV12 on a V4L2 output node and feeds it whole frames through write().
#include "platform/v4l2/v4l2_output_sink.hpp"

#include "core/base/color_convert.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace moodcam {

namespace {

std::uint32_t v4l2PixelFormat(PixelFormat format) noexcept
{
	switch (format) {
	case PixelFormat::Yuyv:
		return V4L2_PIX_FMT_YUYV;
	case PixelFormat::Nv12:
		return V4L2_PIX_FMT_NV12;
	default:
		return 0;
	}
}

std::string openHint(int error) { return v4l2OpenHint(error, "is v4l2loopback loaded?"); }

} // namespace

V4l2OutputSink::V4l2OutputSink(std::string devicePath, PixelFormat deviceFormat, V4l2Io &io)
	: path_(std::move(devicePath)), deviceFormat_(deviceFormat), io_(io)
{}

V4l2OutputSink::~V4l2OutputSink() { (void)close(); }

Status V4l2OutputSink::open(const SinkFormat &format)
{
	(void)close();
	const std::string what = "v4l2 output '" + path_ + "'";
	const std::uint32_t fourcc = v4l2PixelFormat(deviceFormat_);
	if (fourcc == 0)
		return invalidArgument(what + ": the device format must be yuyv or nv12, not " + pixelFormatName(deviceFormat_));
	const std::string fourccName = fourccText(fourcc);
	if (!sizeValidFor(deviceFormat_, format.width, format.height))
		return invalidArgument(what + ": " + sizeText(format.width, format.height) + " is not a valid " + fourccName +
				       " frame size (" + (deviceFormat_ == PixelFormat::Nv12 ? "width and height" : "width") +
				       " must be even)");
	if (!(format.fps > 0.0 && format.fps <= 1000.0))
		return invalidArgument(what + ": frame rate " + fpsText(format.fps) + " fps is not in (0, 1000]");

	const int rawFd = io_.open(path_.c_str(), O_RDWR | O_CLOEXEC);
	if (rawFd < 0) {
		const int error = errno;
		return v4l2Status("open", path_, error, openHint(error));
	}
	UniqueFd fd(io_, rawFd);

	v4l2_capability cap {};
	if (io_.ioctl(fd.get(), VIDIOC_QUERYCAP, &cap) < 0) {
		const int error = errno;
		// ENOSYS: what qemu-user answers for an ioctl it cannot pass on; the kernel says ENOTTY.
		const bool notV4l2 = error == ENOTTY || error == ENOSYS;
		return v4l2Status("VIDIOC_QUERYCAP", path_, error, notV4l2 ? "'" + path_ + "' is not a V4L2 device" : "");
	}
	// A node of a multi-node driver reports the whole device in capabilities; device_caps is its own.
	const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
	if (!(caps & V4L2_CAP_VIDEO_OUTPUT)) {
		// With exclusive_caps=1 a loopback node turns capture-only while another program feeds it.
		const char *driver = reinterpret_cast<const char *>(cap.driver);
		if ((caps & V4L2_CAP_VIDEO_CAPTURE) && std::strncmp(driver, "v4l2 loopback", sizeof(cap.driver)) == 0)
			return unavailable("'" + path_ + "' is a v4l2loopback node that offers capture only: another program is already " +
					   "writing to it (exclusive_caps=1)");
		return invalidArgument("'" + path_ + "' is not a video output device (is v4l2loopback loaded?)");
	}
	if (!(caps & V4L2_CAP_READWRITE))
		return invalidArgument("'" + path_ + "' does not take frames by write() (no V4L2_CAP_READWRITE)");

	const std::size_t minStride = minStrideBytes(deviceFormat_, format.width, 0);
	v4l2_format asked {};
	asked.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
	v4l2_pix_format &pix = asked.fmt.pix;
	pix.width = static_cast<std::uint32_t>(format.width);
	pix.height = static_cast<std::uint32_t>(format.height);
	pix.pixelformat = fourcc;
	pix.field = V4L2_FIELD_NONE;
	pix.bytesperline = static_cast<std::uint32_t>(minStride);
	pix.sizeimage = static_cast<std::uint32_t>(imageBytes(deviceFormat_, format.width, format.height));
	// Our converters produce BT.601 limited range, which is what SMPTE 170M tells consumers; the
	// magic marks the encoding fields after it as filled in rather than garbage.
	pix.colorspace = V4L2_COLORSPACE_SMPTE170M;
	pix.priv = V4L2_PIX_FMT_PRIV_MAGIC;
	pix.ycbcr_enc = V4L2_YCBCR_ENC_601;
	pix.quantization = V4L2_QUANTIZATION_LIM_RANGE;
	pix.xfer_func = V4L2_XFER_FUNC_709;
	v4l2_format got = asked;
	if (io_.ioctl(fd.get(), VIDIOC_S_FMT, &got) < 0) {
		const int error = errno;
		return v4l2Status("VIDIOC_S_FMT", path_, error);
	}

	const v4l2_pix_format &given = got.fmt.pix;
	if (given.pixelformat != fourcc)
		return invalidArgument("'" + path_ + "' does not take " + fourccName + " frames (the driver offered " +
				       fourccText(given.pixelformat) + ")");
	if (given.width != pix.width || given.height != pix.height)
		return invalidArgument("'" + path_ + "' does not take " + sizeText(format.width, format.height) +
				       " frames (the driver adjusted the size to " + sizeText(given.width, given.height) + ")");
	const std::size_t stride = given.bytesperline == 0 ? minStride : given.bytesperline;
	const std::size_t needed = stride * static_cast<std::size_t>(format.height) +
				   (deviceFormat_ == PixelFormat::Nv12 ? stride * static_cast<std::size_t>(format.height / 2) : 0);
	// More than twice the frame is not padding but a driver that means some other layout.
	if (stride < minStride || given.sizeimage < needed || given.sizeimage > 2 * needed)
		return invalidArgument("'" + path_ + "' wants " + sizeText(format.width, format.height) + " " + fourccName + " frames of " +
				       std::to_string(given.sizeimage) + " bytes with rows of " + std::to_string(given.bytesperline) +
				       " bytes; such a frame is " + std::to_string(needed) + " bytes with rows of at least " +
				       std::to_string(minStride));

	std::string warning;
	v4l2_streamparm parm {};
	parm.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
	parm.parm.output.timeperframe = frameInterval(format.fps);
	const v4l2_fract askedInterval = parm.parm.output.timeperframe;
	if (io_.ioctl(fd.get(), VIDIOC_S_PARM, &parm) < 0) {
		// Consumers then pace by arrival; the frames still flow, so this is no reason to fail.
		const int error = errno;
		warning = v4l2ErrorText("VIDIOC_S_PARM", path_, error) + ": frame rate not set";
	} else {
		const v4l2_fract &set = parm.parm.output.timeperframe;
		if (set.numerator != 0 && set.denominator != 0 && !sameInterval(set, askedInterval))
			warning = "'" + path_ + "' runs at " + fpsText(static_cast<double>(set.denominator) / set.numerator) +
				  " fps, not " + fpsText(format.fps);
	}

	buffer_.assign(given.sizeimage, 0);
	view_ = {};
	view_.width = format.width;
	view_.height = format.height;
	view_.format = deviceFormat_;
	view_.planes[0] = buffer_.data();
	view_.strides[0] = stride;
	if (deviceFormat_ == PixelFormat::Nv12) {
		view_.planes[1] = buffer_.data() + stride * static_cast<std::size_t>(format.height);
		view_.strides[1] = stride;
	}
	fillBlack();
	frameBytes_ = given.sizeimage;
	width_ = format.width;
	height_ = format.height;
	fps_ = format.fps;
	warning_ = std::move(warning);
	framesWritten_ = 0;
	framesDropped_ = 0;
	error_.clear();
	fd_ = std::move(fd);
	return Status::ok();
}

// Black in limited range is Y 16, Cb = Cr = 128; zero bytes would show as green.
void V4l2OutputSink::fillBlack() noexcept
{
	if (deviceFormat_ == PixelFormat::Yuyv) {
		for (std::size_t i = 0; i < buffer_.size(); ++i)
			buffer_[i] = (i % 2 == 0) ? 16 : 128;
		return;
	}
	const std::size_t lumaBytes = static_cast<std::size_t>(view_.planes[1] - view_.planes[0]);
	std::fill(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(lumaBytes), std::uint8_t { 16 });
	std::fill(buffer_.begin() + static_cast<std::ptrdiff_t>(lumaBytes), buffer_.end(), std::uint8_t { 128 });
}

bool V4l2OutputSink::write(const ImageView &frame) noexcept
{
	if (!fd_) {
		error_.set("v4l2 output '%s': not open", path_.c_str());
		return false;
	}
	if (frame.width != width_ || frame.height != height_) {
		error_.set("v4l2 output '%s': frame is %dx%d, the device takes %dx%d", path_.c_str(), frame.width, frame.height, width_,
			   height_);
		return false;
	}
	if (!convertImage(frame, view_)) {
		error_.set("v4l2 output '%s': cannot convert a %dx%d %s frame to %s", path_.c_str(), frame.width, frame.height,
			   pixelFormatName(frame.format), pixelFormatName(deviceFormat_));
		return false;
	}
	return writeBuffer();
}

bool V4l2OutputSink::repeatLast() noexcept
{
	if (!fd_) {
		error_.set("v4l2 output '%s': not open", path_.c_str());
		return false;
	}
	return writeBuffer();
}

bool V4l2OutputSink::writeBuffer() noexcept
{
	// v4l2loopback takes one whole frame per write() call; the loop serves drivers and pipes that
	// take less. Each pass either makes progress or returns, so it ends.
	std::size_t done = 0;
	while (done < frameBytes_) {
		const ssize_t n = io_.write(fd_.get(), buffer_.data() + done, frameBytes_ - done);
		if (n > 0) {
			done += static_cast<std::size_t>(n);
			continue;
		}
		if (n == 0) {
			error_.set("write on %s: the device took none of the last %zu bytes of the frame", path_.c_str(),
				   frameBytes_ - done);
			return false;
		}
		const int error = errno;
		if (error == EAGAIN || error == EWOULDBLOCK) {
			++framesDropped_;
			error_.set("write on %s: frame dropped after %zu of %zu bytes, the device is busy (EAGAIN)", path_.c_str(), done,
				   frameBytes_);
			return false;
		}
		setV4l2Error(error_, "write", path_.c_str(), error);
		return false;
	}
	++framesWritten_;
	return true;
}

Status V4l2OutputSink::close()
{
	if (!fd_)
		return Status::ok();
	const int rc = fd_.reset();
	const int error = errno;
	buffer_ = {};
	view_ = {};
	frameBytes_ = 0;
	width_ = 0;
	height_ = 0;
	if (rc < 0)
		return v4l2Status("close", path_, error);
	return Status::ok();
}

std::string V4l2OutputSink::description() const
{
	std::string text = "v4l2 output '" + path_ + "'";
	const std::uint32_t fourcc = v4l2PixelFormat(deviceFormat_);
	const std::string formatName = fourcc != 0 ? fourccText(fourcc) : std::string(pixelFormatName(deviceFormat_));
	// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
	text += ' ';
	if (fd_) {
		text += sizeText(width_, height_);
		text += ' ';
		text += formatName;
		text += " @";
		text += fpsText(fps_);
		text += " fps";
	} else {
		text += formatName;
		text += " (not open)";
	}
	if (!warning_.empty()) {
		text += " (";
		text += warning_;
		text += ')';
	}
	return text;
}

} // namespace moodcam
