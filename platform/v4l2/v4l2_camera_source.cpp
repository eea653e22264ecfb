// Opens a webcam's capture node, negotiates YUYV or MJPEG, and streams frames through mmap'd buffers.
#include "platform/v4l2/v4l2_camera_source.hpp"

#include "core/base/color_convert.hpp"
#include "platform/file/cv_view.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace moodcam {

// Kept apart from the header so only this file sees OpenCV.
struct V4l2CameraSource::MjpegDecoder {
	// Where a frame decodes when dst is not BGR; imdecode reuses it while the size stays.
	cv::Mat decoded;
};

namespace {

constexpr int kMaxSide = 8192;
// Bounds for the enumerations, so a driver that never says EINVAL cannot loop us forever.
constexpr std::uint32_t kMaxFormats = 64;
constexpr std::uint32_t kMaxFrameSizes = 64;
constexpr std::size_t kMaxOffersListed = 24;

// In order of preference: YUYV needs no decoding; MJPEG is what most webcams give at 720p and up.
// A few drivers call their motion JPEG plain JPEG.
constexpr std::uint32_t kWantedFourccs[] = { V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_JPEG };

std::string openHint(int error) { return v4l2OpenHint(error, "is the camera plugged in?"); }

bool isMjpeg(std::uint32_t fourcc) noexcept { return fourcc == V4L2_PIX_FMT_MJPEG || fourcc == V4L2_PIX_FMT_JPEG; }

// What S_FMT made of a format we asked for.
struct DriverAnswer {
	std::uint32_t asked;
	v4l2_pix_format given;
};

// Of the sizes S_FMT proposed in a wanted format, the one to fit to width x height: the smallest
// that covers it, so nothing is scaled up, or else the largest. Null when none is usable.
const DriverAnswer *nearestAnswer(const std::vector<DriverAnswer> &answers, int width, int height) noexcept
{
	const DriverAnswer *best = nullptr;
	bool bestCovers = false;
	std::int64_t bestArea = 0;
	for (const DriverAnswer &a : answers) {
		const int w = static_cast<int>(a.given.width), h = static_cast<int>(a.given.height);
		if (a.given.pixelformat != a.asked || w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide ||
		    (a.asked == V4L2_PIX_FMT_YUYV && w % 2 != 0))
			continue;
		const bool covers = w >= width && h >= height;
		const std::int64_t area = std::int64_t { w } * h;
		if (!best || (covers && !bestCovers) || (covers == bestCovers && (covers ? area < bestArea : area > bestArea))) {
			best = &a;
			bestCovers = covers;
			bestArea = area;
		}
	}
	return best;
}

// "640x480 YUYV, 1280x720 MJPG, 320x240 to 1920x1080 GREY, H264": the sizes from ENUM_FRAMESIZES,
// or, where the driver cannot list them, the size its S_FMT answer proposed.
std::string offeredFormatsText(V4l2Io &io, int fd, const std::vector<std::uint32_t> &fourccs, const std::vector<DriverAnswer> &answers)
{
	std::vector<std::string> offers;
	for (const std::uint32_t fourcc : fourccs) {
		const std::string name = fourccText(fourcc);
		std::size_t listed = 0;
		for (std::uint32_t i = 0; i < kMaxFrameSizes; ++i) {
			v4l2_frmsizeenum size {};
			size.index = i;
			size.pixel_format = fourcc;
			if (io.ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &size) < 0)
				break;
			if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
				offers.push_back(sizeText(size.discrete.width, size.discrete.height) + " " + name);
				++listed;
				continue;
			}
			// Stepwise and continuous ranges come as one entry.
			offers.push_back(sizeText(size.stepwise.min_width, size.stepwise.min_height) + " to " +
					 sizeText(size.stepwise.max_width, size.stepwise.max_height) + " " + name);
			++listed;
			break;
		}
		if (listed > 0)
			continue;
		const auto answer = std::find_if(answers.begin(), answers.end(), [&](const DriverAnswer &a) { return a.asked == fourcc; });
		if (answer != answers.end() && answer->given.pixelformat == fourcc)
			offers.push_back(sizeText(answer->given.width, answer->given.height) + " " + name);
		else
			offers.push_back(name);
	}
	if (offers.empty())
		return "no formats at all";
	std::string text;
	for (std::size_t i = 0; i < offers.size() && i < kMaxOffersListed; ++i) {
		if (i > 0)
			text += ", ";
		text += offers[i];
	}
	if (offers.size() > kMaxOffersListed)
		text += ", ... (" + std::to_string(offers.size() - kMaxOffersListed) + " more)";
	return text;
}

// Walks a JPEG's marker segments (ITU-T T.81 annex B) from SOI to the first SOS and takes the
// frame size from the SOF segment. False when they are cut short or malformed, or no scan follows.
bool readJpegHeader(const std::uint8_t *p, std::size_t n, int &width, int &height) noexcept
{
	if (n < 4 || p[0] != 0xff || p[1] != 0xd8)
		return false;
	bool haveSize = false;
	std::size_t i = 2;
	while (i + 4 <= n) {
		if (p[i] != 0xff)
			return false;
		const std::uint8_t marker = p[i + 1];
		if (marker == 0xff) { // a fill byte before the marker
			++i;
			continue;
		}
		i += 2;
		if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) // TEM, RSTn: no length
			continue;
		if (marker == 0xd8 || marker == 0xd9) // a second SOI, or EOI before any scan
			return false;
		const std::size_t length = (std::size_t { p[i] } << 8) | p[i + 1]; // counts its own two bytes
		if (length < 2 || i + length > n)
			return false;
		// SOF0..SOF15, less DHT (C4), JPG (C8) and DAC (CC): precision, height, width, ...
		const bool startOfFrame = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
		if (startOfFrame) {
			if (length < 8)
				return false;
			height = (p[i + 3] << 8) | p[i + 4];
			width = (p[i + 5] << 8) | p[i + 6];
			haveSize = width > 0 && height > 0;
		}
		if (marker == 0xda) // SOS: entropy-coded data follows the header
			return haveSize && i + length < n;
		i += length;
	}
	return false;
}

} // namespace

V4l2CameraSource::V4l2CameraSource(std::string devicePath, int width, int height, double fps, V4l2Io &io)
	: path_(std::move(devicePath)), wantWidth_(width), wantHeight_(height), wantFps_(fps), io_(io)
{}

V4l2CameraSource::~V4l2CameraSource() { close(); }

Status V4l2CameraSource::open()
{
	close();
	interrupted_.store(false, std::memory_order_relaxed);
	warning_.clear();
	error_.clear();
	lastTimestampNs_ = -1;
	Status status = start();
	if (!status.isOk())
		close();
	return status;
}

Status V4l2CameraSource::start()
{
	const std::string what = "camera '" + path_ + "'";
	if (wantWidth_ <= 0 || wantHeight_ <= 0 || wantWidth_ > kMaxSide || wantHeight_ > kMaxSide)
		return invalidArgument(what + ": size " + sizeText(wantWidth_, wantHeight_) + " is not in 1x1.." +
				       sizeText(kMaxSide, kMaxSide));
	if (!(wantFps_ > 0.0 && wantFps_ <= 1000.0))
		return invalidArgument(what + ": frame rate " + fpsText(wantFps_) + " fps is not in (0, 1000]");

	// Non-blocking, so a DQBUF with nothing ready says EAGAIN instead of hanging past interrupt().
	const int rawFd = io_.open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
	if (rawFd < 0) {
		const int error = errno;
		return v4l2Status("open", path_, error, openHint(error));
	}
	fd_ = UniqueFd(io_, rawFd);

	v4l2_capability cap {};
	if (io_.ioctl(fd_.get(), VIDIOC_QUERYCAP, &cap) < 0) {
		const int error = errno;
		// ENOSYS: what qemu-user answers for an ioctl it cannot pass on; the kernel says ENOTTY.
		const bool notV4l2 = error == ENOTTY || error == ENOSYS;
		return v4l2Status("VIDIOC_QUERYCAP", path_, error, notV4l2 ? "'" + path_ + "' is not a V4L2 device" : "");
	}
	// A UVC camera has two nodes, picture and metadata; capabilities describes the whole device
	// and device_caps this node.
	const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
	const std::string named =
		what + " (" + fieldText(cap.driver, sizeof(cap.driver)) + " '" + fieldText(cap.card, sizeof(cap.card)) + "')";
	if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
		std::string hint;
		if (caps & V4L2_CAP_META_CAPTURE)
			hint = " (it carries only metadata; a UVC camera's picture is usually on the node numbered just before it)";
		else if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
			hint = " (it offers only the multi-planar API, which this source does not speak)";
		else if (caps & V4L2_CAP_VIDEO_OUTPUT)
			hint = " (it is a video output, such as a v4l2loopback node)";
		return invalidArgument(named + " is not a video capture device" + hint);
	}
	if (!(caps & V4L2_CAP_STREAMING))
		return invalidArgument(named + " cannot stream frames (no V4L2_CAP_STREAMING)");

	MOODCAM_TRY(negotiateFormat());
	setFrameRate();
	MOODCAM_TRY(mapBuffers());
	if (isMjpeg(fourcc_)) {
		mjpeg_ = std::make_unique<MjpegDecoder>();
		mjpeg_->decoded.create(height_, width_, CV_8UC3);
	}

	int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	if (io_.ioctl(fd_.get(), VIDIOC_STREAMON, &type) < 0) {
		const int error = errno;
		return v4l2Status("VIDIOC_STREAMON", path_, error,
				  error == ENOSPC ? "too little USB bandwidth; try a smaller size or MJPEG" : "");
	}
	streaming_ = true;

	info_ = {};
	info_.width = width_;
	info_.height = height_;
	info_.fps = fps_;
	info_.live = true;
	info_.frameCount = -1;
	// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
	std::string description = "v4l2 camera '";
	description += path_;
	description += "' ";
	description += sizeText(width_, height_);
	description += ' ';
	description += fourccText(fourcc_);
	description += " @";
	description += fpsText(fps_);
	description += " fps";
	if (!warning_.empty()) {
		description += " (";
		description += warning_;
		description += ')';
	}
	info_.description = std::move(description);
	return Status::ok();
}

Status V4l2CameraSource::negotiateFormat()
{
	std::vector<std::uint32_t> offered;
	for (std::uint32_t i = 0; i < kMaxFormats; ++i) {
		v4l2_fmtdesc desc {};
		desc.index = i;
		desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		if (io_.ioctl(fd_.get(), VIDIOC_ENUM_FMT, &desc) < 0) {
			const int error = errno;
			if (error == EINVAL) // the end of the list
				break;
			return v4l2Status("VIDIOC_ENUM_FMT", path_, error);
		}
		offered.push_back(desc.pixelformat);
	}

	// S_FMT is the driver's final word on a size, so each wanted format is tried in turn at the
	// asked size; what it answered instead is kept, for the nearest size and for the message.
	std::vector<DriverAnswer> answers;
	for (const std::uint32_t fourcc : kWantedFourccs) {
		if (std::find(offered.begin(), offered.end(), fourcc) == offered.end())
			continue;
		v4l2_pix_format given {};
		MOODCAM_TRY(setFormat(fourcc, static_cast<std::uint32_t>(wantWidth_), static_cast<std::uint32_t>(wantHeight_), given));
		if (given.pixelformat == fourcc && given.width == static_cast<std::uint32_t>(wantWidth_) &&
		    given.height == static_cast<std::uint32_t>(wantHeight_))
			return takeFormat(fourcc, given);
		answers.push_back({ fourcc, given });
	}
	// No wanted format at the asked size: take the size the driver proposed that is nearest, and
	// the pipeline fits it to the asked one (input.fit).
	if (const DriverAnswer *nearest = nearestAnswer(answers, wantWidth_, wantHeight_)) {
		v4l2_pix_format given {};
		MOODCAM_TRY(setFormat(nearest->asked, nearest->given.width, nearest->given.height, given));
		if (given.pixelformat == nearest->asked && given.width == nearest->given.width && given.height == nearest->given.height)
			return takeFormat(nearest->asked, given);
	}
	return invalidArgument("camera '" + path_ + "' cannot give " + sizeText(wantWidth_, wantHeight_) + " YUYV or MJPEG; it offers " +
			       offeredFormatsText(io_, fd_.get(), offered, answers));
}

Status V4l2CameraSource::setFormat(std::uint32_t fourcc, std::uint32_t width, std::uint32_t height, v4l2_pix_format &given)
{
	v4l2_format format {};
	format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	v4l2_pix_format &pix = format.fmt.pix;
	pix.width = width;
	pix.height = height;
	pix.pixelformat = fourcc;
	pix.field = V4L2_FIELD_NONE;
	if (io_.ioctl(fd_.get(), VIDIOC_S_FMT, &format) < 0) {
		const int error = errno;
		return v4l2Status("VIDIOC_S_FMT", path_, error, error == EBUSY ? "is another program using it?" : "");
	}
	given = format.fmt.pix; // S_FMT writes its answer over the request
	return Status::ok();
}

Status V4l2CameraSource::takeFormat(std::uint32_t fourcc, const v4l2_pix_format &given)
{
	const int width = static_cast<int>(given.width), height = static_cast<int>(given.height);
	if (fourcc == V4L2_PIX_FMT_YUYV) {
		const std::size_t minStride = minStrideBytes(PixelFormat::Yuyv, width, 0);
		const std::size_t stride = given.bytesperline == 0 ? minStride : given.bytesperline;
		const std::size_t needed = stride * static_cast<std::size_t>(height);
		// More than twice the frame is not padding but a driver that means some other layout.
		if (stride < minStride || stride > 2 * minStride || given.sizeimage < needed)
			return invalidArgument("camera '" + path_ + "' wants " + sizeText(width, height) + " YUYV frames of " +
					       std::to_string(given.sizeimage) + " bytes with rows of " +
					       std::to_string(given.bytesperline) + " bytes; such a frame is at least " +
					       std::to_string(needed) + " bytes with rows of " + std::to_string(minStride) + " to " +
					       std::to_string(2 * minStride));
		stride_ = stride;
		frameBytes_ = needed;
	}
	fourcc_ = fourcc;
	width_ = width;
	height_ = height;
	return Status::ok();
}

void V4l2CameraSource::setFrameRate()
{
	fps_ = wantFps_;
	v4l2_streamparm parm {};
	parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	parm.parm.capture.timeperframe = frameInterval(wantFps_);
	const v4l2_fract asked = parm.parm.capture.timeperframe;
	// Frames flow at the camera's own rate whatever S_PARM says, so none of this fails the open.
	if (io_.ioctl(fd_.get(), VIDIOC_S_PARM, &parm) < 0) {
		const int error = errno;
		warning_ = v4l2ErrorText("VIDIOC_S_PARM", path_, error) + ": frame rate not set";
		return;
	}
	if (!(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
		warning_ = "camera '" + path_ + "' cannot set its frame rate; it runs at its own pace";
		return;
	}
	const v4l2_fract &set = parm.parm.capture.timeperframe;
	if (set.numerator != 0 && set.denominator != 0 && !sameInterval(set, asked)) {
		fps_ = static_cast<double>(set.denominator) / set.numerator;
		warning_ = "camera '" + path_ + "' runs at " + fpsText(fps_) + " fps, not " + fpsText(wantFps_);
	}
}

Status V4l2CameraSource::mapBuffers()
{
	v4l2_requestbuffers request {};
	request.count = kBufferCount;
	request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	request.memory = V4L2_MEMORY_MMAP;
	if (io_.ioctl(fd_.get(), VIDIOC_REQBUFS, &request) < 0) {
		const int error = errno;
		return v4l2Status("VIDIOC_REQBUFS", path_, error, error == EINVAL ? "the driver cannot stream into mmap'd buffers" : "");
	}
	buffersRequested_ = true;
	if (request.count == 0)
		return unavailable("VIDIOC_REQBUFS on " + path_ + ": the driver granted no buffers");

	buffers_.reserve(request.count);
	for (std::uint32_t i = 0; i < request.count; ++i) {
		v4l2_buffer buffer {};
		buffer.index = i;
		buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		buffer.memory = V4L2_MEMORY_MMAP;
		if (io_.ioctl(fd_.get(), VIDIOC_QUERYBUF, &buffer) < 0) {
			const int error = errno;
			return v4l2Status("VIDIOC_QUERYBUF", path_, error);
		}
		if (fourcc_ == V4L2_PIX_FMT_YUYV && buffer.length < frameBytes_)
			return invalidArgument("camera '" + path_ + "' buffer " + std::to_string(i) + " holds " +
					       std::to_string(buffer.length) + " bytes; a " + sizeText(width_, height_) +
					       " YUYV frame needs " + std::to_string(frameBytes_));
		// Read-only: frames are only ever read, and a capture queue needs no more.
		void *data = io_.mmap(nullptr, buffer.length, PROT_READ, MAP_SHARED, fd_.get(), static_cast<off_t>(buffer.m.offset));
		if (data == MAP_FAILED) {
			const int error = errno;
			return v4l2Status("mmap", path_, error);
		}
		buffers_.emplace_back(io_, data, buffer.length);
	}
	for (std::uint32_t i = 0; i < request.count; ++i) {
		v4l2_buffer buffer {};
		buffer.index = i;
		buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		buffer.memory = V4L2_MEMORY_MMAP;
		if (io_.ioctl(fd_.get(), VIDIOC_QBUF, &buffer) < 0) {
			const int error = errno;
			return v4l2Status("VIDIOC_QBUF", path_, error);
		}
	}
	return Status::ok();
}

void V4l2CameraSource::close() noexcept
{
	if (!fd_)
		return;
	// The order matters: STREAMOFF takes the buffers back from the driver, and older kernels
	// refuse to free buffers (REQBUFS 0) that are still mapped. Errors are ignored: after an
	// unplug every call fails, and closing the node frees it all anyway.
	if (streaming_) {
		int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		(void)io_.ioctl(fd_.get(), VIDIOC_STREAMOFF, &type);
		streaming_ = false;
	}
	buffers_.clear();
	if (buffersRequested_) {
		v4l2_requestbuffers request {};
		request.count = 0;
		request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
		request.memory = V4L2_MEMORY_MMAP;
		(void)io_.ioctl(fd_.get(), VIDIOC_REQBUFS, &request);
		buffersRequested_ = false;
	}
	(void)fd_.reset();
	mjpeg_.reset();
	fourcc_ = 0;
	width_ = height_ = 0;
	stride_ = 0;
	frameBytes_ = 0;
	fps_ = 0.0;
	info_ = {};
}

ReadResult V4l2CameraSource::read(const ImageView &dst) noexcept
{
	if (!fd_) {
		error_.set("camera '%s': not open", path_.c_str());
		return ReadResult::Error;
	}
	// Checked before a buffer is taken, so a caller's mistake costs no frame.
	if (dst.empty() || dst.width != info_.width || dst.height != info_.height) {
		error_.set("camera '%s': destination is %dx%d, frames are %dx%d", path_.c_str(), dst.width, dst.height, info_.width,
			   info_.height);
		return ReadResult::Error;
	}

	// Short slices rather than one long poll: interrupt() only sets a flag, and the flag is seen
	// within a slice. That needs no extra descriptor for a wake-up.
	bool deviceError = false;
	for (int waitedMs = 0;; waitedMs += kPollSliceMs) {
		if (interrupted_.load(std::memory_order_relaxed))
			return ReadResult::End;
		if (waitedMs >= kReadTimeoutMs)
			return ReadResult::Timeout;
		pollfd pfd {};
		pfd.fd = fd_.get();
		pfd.events = POLLIN;
		const int rc = io_.poll(&pfd, 1, kPollSliceMs);
		if (rc < 0) {
			setV4l2Error(error_, "poll", path_.c_str(), errno);
			return ReadResult::Error;
		}
		if (rc > 0) {
			deviceError = (pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0 && (pfd.revents & POLLIN) == 0;
			break;
		}
	}

	v4l2_buffer buffer {};
	buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	buffer.memory = V4L2_MEMORY_MMAP;
	if (io_.ioctl(fd_.get(), VIDIOC_DQBUF, &buffer) < 0) {
		const int error = errno;
		if (error == EAGAIN && !deviceError)
			return ReadResult::Timeout;
		if (error == EAGAIN)
			error_.set("camera '%s' reports an error and has no frame (poll: POLLERR)", path_.c_str());
		else
			setIoctlError("VIDIOC_DQBUF", error);
		return ReadResult::Error;
	}
	if (buffer.index >= buffers_.size()) {
		error_.set("camera '%s': the driver returned buffer %u, it has only %zu", path_.c_str(), buffer.index, buffers_.size());
		return ReadResult::Error;
	}

	bool delivered = false;
	if (buffer.flags & V4L2_BUF_FLAG_ERROR)
		error_.set("camera '%s' delivered a damaged frame (V4L2_BUF_FLAG_ERROR)", path_.c_str());
	else
		delivered = deliver(buffer.index, buffer.bytesused, dst);
	// Whatever became of the frame, the driver gets its buffer back, or the queue runs dry.
	if (!requeue(buffer.index) || !delivered)
		return ReadResult::Error;

	if ((buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC)
		lastTimestampNs_ = static_cast<std::int64_t>(buffer.timestamp.tv_sec) * 1'000'000'000 +
				   static_cast<std::int64_t>(buffer.timestamp.tv_usec) * 1'000;
	else
		lastTimestampNs_ = -1; // not on the loop's clock: let the loop stamp it
	return ReadResult::Frame;
}

bool V4l2CameraSource::deliver(std::uint32_t index, std::uint32_t bytesUsed, const ImageView &dst) noexcept
{
	const MappedBuffer &buffer = buffers_[index];
	if (bytesUsed > buffer.length()) {
		error_.set("camera '%s': the driver says %u bytes of a %zu-byte buffer are in use", path_.c_str(), bytesUsed,
			   buffer.length());
		return false;
	}
	if (fourcc_ == V4L2_PIX_FMT_YUYV) {
		if (bytesUsed < frameBytes_) {
			error_.set("camera '%s' delivered a short frame: %u of %zu bytes", path_.c_str(), bytesUsed, frameBytes_);
			return false;
		}
		ImageView src;
		src.planes[0] = buffer.data();
		src.strides[0] = stride_;
		src.width = info_.width;
		src.height = info_.height;
		src.format = PixelFormat::Yuyv;
		if (!convertImage(src, dst)) {
			error_.set("camera '%s': cannot convert a %dx%d YUYV frame to %s", path_.c_str(), src.width, src.height,
				   pixelFormatName(dst.format));
			return false;
		}
		return true;
	}

	// OpenCV 4.6's imdecode into a given Mat leaves it untouched, and returns it, when the headers
	// do not parse: the failure would pass for a frame. So the headers are walked here first.
	const std::uint8_t *bytes = buffer.data();
	int width = 0;
	int height = 0;
	if (!readJpegHeader(bytes, bytesUsed, width, height)) {
		error_.set("camera '%s' sent a corrupt MJPEG frame (%u bytes without a complete JPEG header)", path_.c_str(), bytesUsed);
		return false;
	}
	if (width != dst.width || height != dst.height) {
		error_.set("camera '%s' sent a %dx%d MJPEG frame, %dx%d was negotiated", path_.c_str(), width, height, dst.width,
			   dst.height);
		return false;
	}
	try {
		const cv::Mat encoded(1, static_cast<int>(bytesUsed), CV_8UC1, const_cast<std::uint8_t *>(bytes));
		// A BGR slot takes the pixels straight from the decoder: imdecode decodes into the memory
		// it is given when the size matches, and releases it when the scan fails.
		cv::Mat direct;
		cv::Mat *target = &mjpeg_->decoded;
		if (dst.format == PixelFormat::Bgr888) {
			direct = bgrMatOf(dst);
			target = &direct;
		}
		const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION, target);
		if (decoded.empty() || decoded.type() != CV_8UC3 || decoded.cols != dst.width || decoded.rows != dst.height) {
			error_.set("camera '%s' sent a corrupt MJPEG frame (%u bytes that do not decode)", path_.c_str(), bytesUsed);
			return false;
		}
		if (decoded.data == dst.planes[0])
			return true;
		if (!convertImage(bgrViewOf(decoded), dst)) {
			error_.set("camera '%s': cannot convert a %dx%d MJPEG frame to %s", path_.c_str(), dst.width, dst.height,
				   pixelFormatName(dst.format));
			return false;
		}
		return true;
	} catch (const std::exception &e) {
		error_.set("camera '%s' sent a corrupt MJPEG frame (%s)", path_.c_str(), e.what());
		return false;
	}
}

bool V4l2CameraSource::requeue(std::uint32_t index) noexcept
{
	v4l2_buffer buffer {};
	buffer.index = index;
	buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
	buffer.memory = V4L2_MEMORY_MMAP;
	if (io_.ioctl(fd_.get(), VIDIOC_QBUF, &buffer) == 0)
		return true;
	setIoctlError("VIDIOC_QBUF", errno);
	return false;
}

// uvcvideo answers ENODEV once the device is gone and EIO when the stream died under it.
void V4l2CameraSource::setIoctlError(const char *operation, int error) noexcept
{
	char buffer[128];
	if (error == ENODEV)
		error_.set("camera '%s' was unplugged (%s: %s)", path_.c_str(), operation, errnoText(error, buffer, sizeof(buffer)));
	else if (error == EIO)
		error_.set("camera '%s' was unplugged or stopped working (%s: %s)", path_.c_str(), operation,
			   errnoText(error, buffer, sizeof(buffer)));
	else
		setV4l2Error(error_, operation, path_.c_str(), error);
}

} // namespace moodcam
