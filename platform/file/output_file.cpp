// The temporary file, the rename and the lock of an output (output_file.hpp).
#include "platform/file/output_file.hpp"

#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <vector>

namespace moodcam {

namespace fs = std::filesystem;

const char *fileErrorWords(int error) noexcept
{
	switch (error) {
	case EACCES:
	case EPERM:
		return "permission denied";
	case EROFS:
		return "read-only file system";
	case ENOSPC:
	case EDQUOT:
		return "no space left on the device";
	case ENOENT:
		return "no such file or folder";
	case ENOTDIR:
		return "a part of the path is not a folder";
	case EISDIR:
		return "is a folder";
	case ELOOP:
		return "is a symbolic link";
	case ENAMETOOLONG:
		return "name too long";
	default:
		return nullptr;
	}
}

std::string describeFileError(int error)
{
	if (const char *words = fileErrorWords(error))
		return words;
	char buffer[128];
	return errnoText(error, buffer, sizeof(buffer));
}

namespace {

mode_t currentUmask() noexcept
{
	// umask can only be read by setting it; set it straight back.
	const mode_t mask = ::umask(0);
	::umask(mask);
	return mask;
}

} // namespace

namespace {

fs::path folderOf(const std::string &target)
{
	const fs::path folder = fs::path(target).parent_path();
	return folder.empty() ? fs::path(".") : folder;
}

} // namespace

Status checkOutputFolder(const std::string &what, const std::string &target, const std::string &folder)
{
	struct stat st {};
	if (::stat(folder.c_str(), &st) != 0)
		return errno == ENOENT ? notFound(what + " '" + target + "': folder '" + folder + "' does not exist")
				       : ioError(what + " '" + target + "': folder '" + folder + "': " + describeFileError(errno));
	if (!S_ISDIR(st.st_mode))
		return invalidArgument(what + " '" + target + "': '" + folder + "' is not a folder");
	return Status::ok();
}

Result<OutputLock> OutputLock::acquire(const std::string &what, const std::string &target)
{
	OutputLock lock;
	std::string name = fs::path(target).filename().string();
	name.insert(0, 1, '.');
	name += ".moodcam-lock";
	lock.path_ = (folderOf(target) / name).string();
	// Whoever holds the lock unlinks it on the way out, so the file locked must still be the one
	// under that name; otherwise try again on the new one.
	for (int attempt = 0; attempt < 5; ++attempt) {
		const int fd = retryOnEintr([&] { return ::open(lock.path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644); });
		if (fd < 0)
			return ioError(what + " '" + target + "': cannot create its lock file '" + lock.path_ +
				       "': " + describeFileError(errno));
		if (retryOnEintr([&] { return ::flock(fd, LOCK_EX | LOCK_NB); }) != 0) {
			const int error = errno;
			::close(fd);
			if (error == EWOULDBLOCK)
				return unavailable(what + " '" + target + "': in use by another moodcam (lock '" + lock.path_ + "')");
			return ioError(what + " '" + target + "': cannot lock '" + lock.path_ + "': " + describeFileError(error));
		}
		struct stat held {
		}, named {};
		if (::fstat(fd, &held) == 0 && ::lstat(lock.path_.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
		    held.st_ino == named.st_ino) {
			lock.fd_ = fd;
			return lock;
		}
		::close(fd);
	}
	return ioError(what + " '" + target + "': cannot lock '" + lock.path_ + "': it keeps being replaced");
}

OutputLock &OutputLock::operator=(OutputLock &&other) noexcept
{
	if (this != &other) {
		release();
		path_ = std::move(other.path_);
		fd_ = other.fd_;
		other.fd_ = -1;
	}
	return *this;
}

void OutputLock::release() noexcept
{
	if (fd_ < 0)
		return;
	// Unlinked while still held: an instance that opened the old name finds it replaced and retries.
	::unlink(path_.c_str());
	::close(fd_);
	fd_ = -1;
}

Result<OutputFile> OutputFile::create(const std::string &what, const std::string &target)
{
	const auto fail = [&](const std::string &why) { return ioError(what + " '" + target + "': " + why); };
	const std::string name = fs::path(target).filename().string();
	if (name.empty() || name == "." || name == "..")
		return invalidArgument(what + " '" + target + "': names a folder, not a file");
	const fs::path folder = folderOf(target);
	MOODCAM_TRY(checkOutputFolder(what, target, folder.string()));

	OutputFile out;
	out.what_ = what;
	out.target_ = target;
	struct stat existing {};
	mode_t mode = 0666 & ~currentUmask();
	if (::stat(target.c_str(), &existing) == 0) {
		if (S_ISDIR(existing.st_mode))
			return invalidArgument(what + " '" + target + "': is a folder");
		if (!S_ISREG(existing.st_mode))
			return invalidArgument(what + " '" + target + "': exists and is not a regular file (a device, pipe or socket)");
		out.targetExisted_ = true;
		mode = existing.st_mode & 07777;
	}
	auto lock = OutputLock::acquire(what, target);
	if (!lock)
		return lock.status();
	out.lock_ = std::move(*lock);

	// The temporary file keeps the target's extension: writers choose the container by it.
	const std::string extension = fs::path(target).extension().string();
	const std::string pattern = (folder / ("." + name + ".moodcam-XXXXXX" + extension)).string();
	std::vector<char> buffer(pattern.begin(), pattern.end());
	buffer.push_back('\0');
	out.fd_ = ::mkostemps(buffer.data(), static_cast<int>(extension.size()), O_CLOEXEC);
	if (out.fd_ < 0)
		return fail("cannot create a file in '" + folder.string() + "': " + describeFileError(errno));
	out.temp_ = buffer.data();
	if (::fchmod(out.fd_, mode) != 0) {
		const int error = errno;
		out.abandon();
		return fail("cannot set the mode of '" + out.temp_ + "': " + describeFileError(error));
	}
	return out;
}

OutputFile::OutputFile(OutputFile &&other) noexcept
	: what_(std::move(other.what_)), target_(std::move(other.target_)), temp_(std::move(other.temp_)), lock_(std::move(other.lock_)),
	  fd_(other.fd_), targetExisted_(other.targetExisted_)
{
	other.fd_ = -1;
	other.temp_.clear();
}

OutputFile &OutputFile::operator=(OutputFile &&other) noexcept
{
	if (this != &other) {
		abandon();
		what_ = std::move(other.what_);
		target_ = std::move(other.target_);
		temp_ = std::move(other.temp_);
		lock_ = std::move(other.lock_);
		fd_ = other.fd_;
		targetExisted_ = other.targetExisted_;
		other.fd_ = -1;
		other.temp_.clear();
	}
	return *this;
}

Status OutputFile::commit()
{
	if (!active())
		return internalError(what_ + " '" + target_ + "': nothing to commit");
	if (::fsync(fd_) != 0) {
		const int error = errno;
		abandon();
		return ioError(what_ + " '" + target_ + "': cannot flush the new file: " + describeFileError(error));
	}
	if (::rename(temp_.c_str(), target_.c_str()) != 0) {
		const int error = errno;
		abandon();
		return ioError(what_ + " '" + target_ + "': cannot put the new file in place: " + describeFileError(error));
	}
	temp_.clear();
	if (const int dir = ::open(folderOf(target_).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
		(void)::fsync(dir); // the rename itself on the disk
		::close(dir);
	}
	::close(fd_);
	fd_ = -1;
	lock_.release();
	return Status::ok();
}

void OutputFile::abandon() noexcept
{
	if (!temp_.empty())
		::unlink(temp_.c_str());
	temp_.clear();
	if (fd_ >= 0)
		::close(fd_);
	fd_ = -1;
	lock_.release();
}

} // namespace moodcam
