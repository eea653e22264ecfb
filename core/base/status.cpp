// Names for status codes, for messages and logs.
#include "core/base/status.hpp"

namespace moodcam {

const char *statusCodeName(StatusCode code) noexcept
{
	switch (code) {
	case StatusCode::Ok:
		return "ok";
	case StatusCode::InvalidArgument:
		return "invalid argument";
	case StatusCode::NotFound:
		return "not found";
	case StatusCode::IoError:
		return "i/o error";
	case StatusCode::Unavailable:
		return "unavailable";
	case StatusCode::Internal:
		return "internal error";
	}
	return "unknown";
}

} // namespace moodcam
