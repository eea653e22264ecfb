// Status and Result<T>: the error values every configure() and loader returns.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <utility>

namespace moodcam {

enum class StatusCode {
	Ok,
	InvalidArgument, // bad input: config value, file contents, frame shape
	NotFound, // a file, device or key that is not there
	IoError, // read/write failed
	Unavailable, // a device or stream that is gone for now
	Internal, // a programmer bug surfaced as a value
};

const char *statusCodeName(StatusCode code) noexcept;

// A status carries a one-line message that names the thing and the problem.
// Creating a non-ok Status allocates; that happens in configure(), never per frame.
class [[nodiscard]] Status
{
public:
	Status() = default;
	Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

	static Status ok() { return {}; }

	bool isOk() const noexcept { return code_ == StatusCode::Ok; }
	explicit operator bool() const noexcept { return isOk(); }
	StatusCode code() const noexcept { return code_; }
	const std::string &message() const noexcept { return message_; }

	// Prefix the message with context: "config 'x.toml': " + message.
	Status withContext(const std::string &context) const
	{
		if (isOk())
			return *this;
		return { code_, context + ": " + message_ };
	}

private:
	StatusCode code_ = StatusCode::Ok;
	std::string message_;
};

inline Status invalidArgument(std::string message) { return { StatusCode::InvalidArgument, std::move(message) }; }
inline Status notFound(std::string message) { return { StatusCode::NotFound, std::move(message) }; }
inline Status ioError(std::string message) { return { StatusCode::IoError, std::move(message) }; }
inline Status unavailable(std::string message) { return { StatusCode::Unavailable, std::move(message) }; }
inline Status internalError(std::string message) { return { StatusCode::Internal, std::move(message) }; }

// A value or the Status that explains why there is none.
template <typename T> class [[nodiscard]] Result
{
public:
	Result(T value) : value_(std::move(value)) {}
	// A Result made from a Status has no value: the status must be an error.
	Result(Status status) : status_(std::move(status)) { assert(!status_.isOk() && "Result from an ok Status has no value"); }

	bool isOk() const noexcept { return status_.isOk(); }
	explicit operator bool() const noexcept { return isOk(); }
	const Status &status() const noexcept { return status_; }

	// Only on an ok Result: reading the value of a failed one is a programmer bug.
	T &value() & { return checked(); }
	const T &value() const & { return const_cast<Result *>(this)->checked(); }
	T &&value() && { return std::move(checked()); }
	T *operator->() { return &checked(); }
	const T *operator->() const { return &const_cast<Result *>(this)->checked(); }
	T &operator*() & { return checked(); }

private:
	T &checked()
	{
		assert(value_.has_value() && "value() of a failed Result");
		return *value_;
	}

	std::optional<T> value_;
	Status status_;
};

} // namespace moodcam

// Return early from a function that returns Status or Result<T>.
#define MOODCAM_TRY(expr)                                                                                                                  \
	do {                                                                                                                               \
		::moodcam::Status status__ = (expr);                                                                                       \
		if (!status__.isOk())                                                                                                      \
			return status__;                                                                                                   \
	} while (0)
