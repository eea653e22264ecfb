// The real V4L2 syscall layer, and the error texts every V4L2 back end shares.
#include "platform/v4l2/v4l2_io.hpp"

#include <fcntl.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace moodcam {

V4l2Io::~V4l2Io() = default;

namespace {

template <typename Call> auto retryOnEintr(Call call) noexcept
{
	decltype(call()) rc;
	do {
		rc = call();
	} while (rc == -1 && errno == EINTR);
	return rc;
}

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

// strerror_r is either the GNU one (returns the text, maybe not in buffer) or the XSI one (fills
// buffer, returns 0 on success); which one depends on feature macros, so take both.
[[maybe_unused]] const char *strerrorResult(const char *text, const char *) noexcept { return text; }
[[maybe_unused]] const char *strerrorResult(int rc, const char *buffer) noexcept { return rc == 0 ? buffer : "Unknown error"; }

StatusCode codeForErrno(int error) noexcept
{
	switch (error) {
	case ENOENT:
	case ENODEV:
	case ENXIO:
		return StatusCode::NotFound;
	case EBUSY:
	case EAGAIN:
		return StatusCode::Unavailable;
	case EINVAL:
	case ENOTTY:
		return StatusCode::InvalidArgument;
	default:
		return StatusCode::IoError;
	}
}

} // namespace

V4l2Io &systemV4l2Io()
{
	static SystemV4l2Io io;
	return io;
}

const char *errnoText(int error, char *buffer, std::size_t size) noexcept
{
	if (size == 0)
		return "Unknown error";
	buffer[0] = '\0';
	return strerrorResult(strerror_r(error, buffer, size), buffer);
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
	return { codeForErrno(error), std::move(message) };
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

} // namespace moodcam
