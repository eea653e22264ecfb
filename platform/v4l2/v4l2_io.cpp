// The real V4L2 syscall layer, and the error texts every V4L2 back end shares.
#include "platform/v4l2/v4l2_io.hpp"

#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace moodcam {

V4l2Io::~V4l2Io() = default;

namespace {

class SystemV4l2Io final : public V4l2Io
{
public:
	int open(const char *path, int flags) override
	{
		return retryOnEintr([&] { return ::open(path, flags); });
	}
	// Never retried: Linux frees the descriptor even when close() reports EINTR, so a retry could
	// close a descriptor another thread has just been given.
	int close(int fd) override { return ::close(fd); }
	int ioctl(int fd, unsigned long request, void *arg) override
	{
		return retryOnEintr([&] { return ::ioctl(fd, request, arg); });
	}
	ssize_t write(int fd, const void *buf, std::size_t n) override
	{
		return retryOnEintr([&] { return ::write(fd, buf, n); });
	}
	// A retry waits the full timeout again; callers wait for frames, where that is harmless.
	int poll(struct pollfd *fds, nfds_t n, int timeoutMs) override
	{
		return retryOnEintr([&] { return ::poll(fds, n, timeoutMs); });
	}
	void *mmap(void *addr, std::size_t length, int prot, int flags, int fd, off_t offset) override
	{
		return ::mmap(addr, length, prot, flags, fd, offset);
	}
	int munmap(void *addr, std::size_t length) override { return ::munmap(addr, length); }
};

} // namespace

V4l2Io &systemV4l2Io()
{
	static SystemV4l2Io io;
	return io;
}

std::string v4l2ErrorText(const char *operation, const std::string &device, int error)
{
	char buffer[128];
	return std::string(operation) + " on " + device + ": " + errnoText(error, buffer, sizeof(buffer));
}

Status v4l2Status(const char *operation, const std::string &device, int error, const std::string &hint)
{
	std::string message = v4l2ErrorText(operation, device, error);
	if (!hint.empty())
		message += " (" + hint + ")";
	return { statusCodeForErrno(error), std::move(message) };
}

void setV4l2Error(ErrorText &out, const char *operation, const char *device, int error) noexcept
{
	char buffer[128];
	out.set("%s on %s: %s", operation, device, errnoText(error, buffer, sizeof(buffer)));
}

std::string fourccText(std::uint32_t fourcc)
{
	std::string text(4, '?');
	for (int i = 0; i < 4; ++i) {
		const auto c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
		if (c >= 0x20 && c < 0x7f)
			text[static_cast<std::size_t>(i)] = c;
	}
	return text;
}

std::string sizeText(long width, long height) { return std::to_string(width) + "x" + std::to_string(height); }

std::string fpsText(double fps)
{
	char text[32];
	std::snprintf(text, sizeof(text), "%g", fps);
	return text;
}

v4l2_fract frameInterval(double fps) noexcept
{
	const double whole = std::round(fps);
	if (std::abs(fps - whole) < 1e-3)
		return { 1, static_cast<std::uint32_t>(whole) };
	const double ntsc = std::round(fps * 1.001);
	if (std::abs(fps * 1.001 - ntsc) < 1e-3)
		return { 1001, static_cast<std::uint32_t>(ntsc) * 1000 };
	return { 1000, static_cast<std::uint32_t>(std::lround(fps * 1000.0)) };
}

bool sameInterval(const v4l2_fract &a, const v4l2_fract &b) noexcept
{
	return std::uint64_t { a.numerator } * b.denominator == std::uint64_t { b.numerator } * a.denominator;
}

std::string v4l2OpenHint(int error, const char *whenMissing)
{
	switch (error) {
	case ENOENT:
	case ENODEV:
	case ENXIO:
		return whenMissing;
	case EACCES:
	case EPERM:
		return "is this user in group 'video'?";
	case EBUSY:
		return "is another program using it?";
	default:
		return {};
	}
}

std::string fieldText(const std::uint8_t *field, std::size_t size)
{
	const char *text = reinterpret_cast<const char *>(field);
	return std::string(text, strnlen(text, size));
}

} // namespace moodcam
