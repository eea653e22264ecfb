// errno text through strerror_r, whichever flavour the C library declares.
#include "platform/system/errno_text.hpp"

#include <cerrno>
#include <cstring>

namespace moodcam {

namespace {

// strerror_r is either the GNU one (returns the text, maybe not in buffer) or the XSI one (fills
// buffer, returns 0 on success); which one depends on feature macros, so take both.
[[maybe_unused]] const char *strerrorResult(const char *text, const char *) noexcept { return text; }
[[maybe_unused]] const char *strerrorResult(int rc, const char *buffer) noexcept { return rc == 0 ? buffer : "Unknown error"; }

} // namespace

const char *errnoText(int error, char *buffer, std::size_t size) noexcept
{
	if (size == 0)
		return "Unknown error";
	buffer[0] = '\0';
	return strerrorResult(strerror_r(error, buffer, size), buffer);
}

StatusCode statusCodeForErrno(int error) noexcept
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

} // namespace moodcam
