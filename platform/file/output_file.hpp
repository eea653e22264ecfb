// An output file that replaces what is there only when the run has made a whole new one.
//
// The data goes into a temporary file beside the target (".<name>.moodcam-XXXXXX<ext>", created
// with O_EXCL, so nothing planted there is followed); commit() renames it over the target. A run
// that fails, or writes nothing, leaves the old file as it was. A lock file beside the target
// (".<name>.moodcam-lock", flock) keeps a second instance off the same output.
#pragma once

#include "core/base/status.hpp"

#include <string>

namespace moodcam {

// What an errno from opening or creating a file means, in words ("permission denied",
// "read-only file system", "no space left on the device", ...).
std::string describeFileError(int error);
// The same without allocating, for the frame path; null for an errno it has no words for.
const char *fileErrorWords(int error) noexcept;

// An flock on ".<name>.moodcam-lock" beside target, held until destroyed.
class OutputLock
{
public:
	static Result<OutputLock> acquire(const std::string &what, const std::string &target);
	OutputLock(OutputLock &&other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) { other.fd_ = -1; }
	OutputLock &operator=(OutputLock &&other) noexcept;
	OutputLock(const OutputLock &) = delete;
	OutputLock &operator=(const OutputLock &) = delete;
	OutputLock() = default; // holds nothing
	~OutputLock() { release(); }
	bool held() const noexcept { return fd_ >= 0; }
	void release() noexcept;

private:
	std::string path_;
	int fd_ = -1;
};

// The folder an output (named target in messages) goes into exists and is a folder.
Status checkOutputFolder(const std::string &what, const std::string &target, const std::string &folder);

class OutputFile
{
public:
	// what: how messages name the file ("output", "trace"). An existing target must be a regular
	// file (or a link to one: the link is replaced, never written through).
	static Result<OutputFile> create(const std::string &what, const std::string &target);

	OutputFile(OutputFile &&other) noexcept;
	OutputFile &operator=(OutputFile &&other) noexcept;
	OutputFile() = default; // inactive
	OutputFile(const OutputFile &) = delete;
	OutputFile &operator=(const OutputFile &) = delete;
	~OutputFile() { abandon(); }

	const std::string &target() const noexcept { return target_; }
	const std::string &tempPath() const noexcept { return temp_; } // for writers that open by name
	int fd() const noexcept { return fd_; } // the temporary file, open for writing
	bool targetExisted() const noexcept { return targetExisted_; }
	bool active() const noexcept { return fd_ >= 0; }

	// The temporary file flushed to the disk and renamed over the target; the lock released.
	Status commit();
	// The temporary file removed, the target untouched; the lock released. Safe to call twice.
	void abandon() noexcept;

private:
	std::string what_, target_, temp_;
	OutputLock lock_;
	int fd_ = -1;
	bool targetExisted_ = false;
};

} // namespace moodcam
