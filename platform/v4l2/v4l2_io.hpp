// The few syscalls V4L2 back ends make, behind an interface so tests can stand in for the kernel.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/status.hpp"
#include "platform/system/errno_text.hpp"

#include <linux/videodev2.h>
#include <poll.h>
#include <sys/types.h>

#include <cstddef>

#include <cstdint>
#include <string>
#include <utility>

namespace moodcam {

// Each call behaves like the syscall of the same name: -1 (MAP_FAILED for mmap) with errno set on
// failure. Pure virtual so a fake that forgets a call cannot fall through to the real kernel.
class V4l2Io
{
public:
	virtual ~V4l2Io();

	virtual int open(const char *path, int flags) = 0;
	virtual int close(int fd) = 0;
	virtual int ioctl(int fd, unsigned long request, void *arg) = 0;
	virtual ssize_t write(int fd, const void *buf, std::size_t n) = 0;
	virtual int poll(struct pollfd *fds, nfds_t n, int timeoutMs) = 0;
	virtual void *mmap(void *addr, std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
	virtual int munmap(void *addr, std::size_t length) = 0;
};

// The real kernel. Calls interrupted by a signal are retried (close() excepted, see the .cpp).
V4l2Io &systemV4l2Io();

// Owns a descriptor opened through a V4l2Io and closes it through the same layer.
class UniqueFd
{
public:
	UniqueFd() = default;
	// Takes fd (which may be -1: then it owns nothing).
	UniqueFd(V4l2Io &io, int fd) noexcept : io_(&io), fd_(fd) {}
	~UniqueFd() { (void)reset(); }
	UniqueFd(const UniqueFd &) = delete;
	UniqueFd &operator=(const UniqueFd &) = delete;
	UniqueFd(UniqueFd &&other) noexcept : io_(std::exchange(other.io_, nullptr)), fd_(std::exchange(other.fd_, -1)) {}
	UniqueFd &operator=(UniqueFd &&other) noexcept
	{
		if (this != &other) {
			(void)reset();
			io_ = std::exchange(other.io_, nullptr);
			fd_ = std::exchange(other.fd_, -1);
		}
		return *this;
	}

	int get() const noexcept { return fd_; }
	bool isValid() const noexcept { return fd_ >= 0; }
	explicit operator bool() const noexcept { return isValid(); }
	// Gives the descriptor up without closing it.
	int release() noexcept { return std::exchange(fd_, -1); }
	// Closes now. Returns close()'s result (errno set on -1), or 0 when nothing was owned.
	int reset() noexcept
	{
		if (fd_ < 0)
			return 0;
		return io_->close(std::exchange(fd_, -1));
	}

private:
	V4l2Io *io_ = nullptr;
	int fd_ = -1;
};

// "VIDIOC_S_FMT on /dev/video10: Invalid argument".
std::string v4l2ErrorText(const char *operation, const std::string &device, int error);
// The same text, plus " (hint)" when hint is not empty, as a Status whose code fits the error
// (ENOENT / ENODEV: NotFound, EBUSY: Unavailable, EINVAL / ENOTTY: InvalidArgument, else IoError).
Status v4l2Status(const char *operation, const std::string &device, int error, const std::string &hint = {});
// The same text into fixed storage, for per-frame paths.
void setV4l2Error(ErrorText &out, const char *operation, const char *device, int error) noexcept;
// A V4L2 fourcc as text ("YUYV", "NV12"); bytes that are not printable show as '?'.
std::string fourccText(std::uint32_t fourcc);

// Shared by the capture source and the output sink.
std::string sizeText(long width, long height); // "1280x720"
std::string fpsText(double fps); // "30", "29.97"
// The V4L2 frame interval for a rate: whole rates and the NTSC family (29.97 = 30000/1001)
// exactly, anything else to a millisecond.
v4l2_fract frameInterval(double fps) noexcept;
bool sameInterval(const v4l2_fract &a, const v4l2_fract &b) noexcept;
// A hint for a failed open: missing (ENOENT, ENODEV, ENXIO) → whenMissing, permissions → the
// video group, EBUSY → another program; else empty.
std::string v4l2OpenHint(int error, const char *whenMissing);
// A fixed-size text field of a V4L2 struct (the driver need not terminate it).
std::string fieldText(const std::uint8_t *field, std::size_t size);

} // namespace moodcam
