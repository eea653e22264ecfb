// errno as text and as a Status code, and EINTR retries, for every adapter that wraps syscalls.
#pragma once

#include "core/base/status.hpp"

#include <cerrno>
#include <cstddef>

namespace moodcam {

// The system's text for an errno value ("Invalid argument"), allocation-free; buffer is used
// only if needed.
const char *errnoText(int error, char *buffer, std::size_t size) noexcept;

// ENOENT / ENODEV / ENXIO: NotFound; EBUSY / EAGAIN: Unavailable; EINVAL / ENOTTY:
// InvalidArgument; anything else IoError.
StatusCode statusCodeForErrno(int error) noexcept;

// Calls a syscall wrapper again while it fails with EINTR (a signal arrived).
template <typename Call> auto retryOnEintr(Call call) noexcept
{
	decltype(call()) rc;
	do {
		rc = call();
	} while (rc == -1 && errno == EINTR);
	return rc;
}

} // namespace moodcam
