// File outputs through OpenCV: a video file or numbered PNG files.
#include "platform/file/file_sinks.hpp"

#include "core/base/color_convert.hpp"
#include "platform/file/cv_view.hpp"
#include "platform/file/output_file.hpp"
#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <vector>

namespace moodcam {

namespace fs = std::filesystem;

namespace {

// Less than 1 MiB left for us on the device that holds file: what a video writer's silent failure
// usually means.
bool onAFullDevice(const std::string &file)
{
	struct statvfs fsStat {};
	const std::string folder = fs::path(file).parent_path().string();
	return ::statvfs(folder.empty() ? "." : folder.c_str(), &fsStat) == 0 && fsStat.f_bavail * fsStat.f_frsize < (1u << 20);
}

// The folder files will be written into must exist and take a file. The probe is a new file of
// a name no one can have planted (mkstemp: O_EXCL), removed again.
Status checkWritableFolder(const std::string &what, const std::string &path, const fs::path &folder)
{
	const fs::path dir = folder.empty() ? fs::path(".") : folder;
	MOODCAM_TRY(checkOutputFolder(what, path, dir.string()));
	std::string probe = (dir / ".moodcam-probe-XXXXXX").string();
	const int fd = ::mkostemp(probe.data(), O_CLOEXEC);
	if (fd < 0)
		return ioError(what + " '" + path + "': folder '" + dir.string() + "' is not writable: " + describeFileError(errno));
	::close(fd);
	::unlink(probe.c_str());
	return Status::ok();
}

// A BGR888 frame for OpenCV: the input itself when it is BGR888, otherwise converted into buffer.
bool asBgr(const ImageView &frame, cv::Mat &buffer, cv::Mat &out) noexcept
{
	if (frame.format == PixelFormat::Bgr888) {
		out = bgrMatOf(frame);
		return true;
	}
	try {
		buffer.create(frame.height, frame.width, CV_8UC3); // once: later frames reuse it
	} catch (const std::exception &) {
		return false;
	}
	if (!convertImage(frame, bgrViewOf(buffer)))
		return false;
	out = buffer;
	return true;
}

class VideoFileSink final : public VideoSink
{
public:
	VideoFileSink(std::string path, std::string fourcc) : path_(std::move(path)), fourcc_(std::move(fourcc)) {}
	// Not closed: as after a failed run.
	~VideoFileSink() override { (void)finish(false); }

	Status open(const SinkFormat &format) override
	{
		if (fourcc_.size() != 4)
			return invalidArgument("output '" + path_ + "': codec '" + fourcc_ + "' must be four characters (e.g. mp4v)");
		// The frames go into a new file beside the output, which replaces it once the video is whole.
		auto file = OutputFile::create("output", path_);
		if (!file)
			return file.status();
		file_ = std::move(*file);
		const int code = cv::VideoWriter::fourcc(fourcc_[0], fourcc_[1], fourcc_[2], fourcc_[3]);
		bool opened = false;
		try {
			opened = writer_.open(file_.tempPath(), cv::CAP_FFMPEG, code, format.fps, cv::Size(format.width, format.height),
					      true) &&
				 writer_.isOpened();
		} catch (const std::exception &) {
			opened = false;
		}
		if (!opened) {
			const bool full = onAFullDevice(file_.tempPath());
			file_.abandon();
			if (full)
				return ioError("output '" + path_ + "': no space left on the device");
			return ioError("output '" + path_ + "': cannot open a '" + fourcc_ +
				       "' video writer (unknown container or codec?)");
		}
		width_ = format.width;
		height_ = format.height;
		return Status::ok();
	}

	bool write(const ImageView &frame) noexcept override
	{
		if (!writer_.isOpened()) {
			error_.set("output '%s': not open", path_.c_str());
			return false;
		}
		if (frame.width != width_ || frame.height != height_) {
			error_.set("output '%s': frame is %dx%d, the video is %dx%d", path_.c_str(), frame.width, frame.height, width_,
				   height_);
			return false;
		}
		cv::Mat bgr;
		if (!asBgr(frame, buffer_, bgr)) {
			error_.set("output '%s': cannot convert %s frame", path_.c_str(), pixelFormatName(frame.format));
			return false;
		}
		try {
			writer_.write(bgr);
		} catch (const std::exception &e) {
			error_.set("output '%s': %s", path_.c_str(), e.what());
			return false;
		}
		++written_;
		return true;
	}

	const char *lastError() const noexcept override { return error_.c_str(); }

	Status close() override { return finish(true); }
	Status closeAfterFailure() override { return finish(false); }
	std::string description() const override { return "video '" + path_ + "' (" + fourcc_ + ")"; }

private:
	// replace: the new video takes the place of one that was there before.
	Status finish(bool replace)
	{
		if (writer_.isOpened())
			writer_.release();
		if (!file_.active())
			return Status::ok();
		if (written_ == 0 || (!replace && file_.targetExisted())) {
			file_.abandon(); // nothing new, or a failed run's part: what was there stays
			return Status::ok();
		}
		if (Status s = checkWritten(); !s) {
			file_.abandon();
			return s;
		}
		return file_.commit();
	}

	Status checkWritten() const
	{
		// VideoWriter reports no write errors: read the finished file's frame count back instead.
		const std::string &written = file_.tempPath();
		std::error_code ec;
		// The writer says nothing of why; a device with no room left is the usual cause.
		const char *why = onAFullDevice(written) ? " (no space left on the device)" : " (write error?)";
		if (fs::file_size(written, ec) == 0 || ec)
			return ioError("output '" + path_ + "': video is empty after writing " + std::to_string(written_) + " frames" +
				       why);
		std::int64_t stored = -1;
		try {
			cv::VideoCapture check(written, cv::CAP_FFMPEG);
			if (check.isOpened())
				stored = static_cast<std::int64_t>(check.get(cv::CAP_PROP_FRAME_COUNT));
		} catch (const std::exception &) {
			stored = -1;
		}
		if (stored < 0)
			return ioError("output '" + path_ + "': the finished video cannot be read back" + why);
		// One frame of slack: containers without a stored count (.mkv) estimate it from the duration.
		if (stored + 1 < written_)
			return ioError("output '" + path_ + "': the video holds " + std::to_string(stored) + " of " +
				       std::to_string(written_) + " frames written" + why);
		return Status::ok();
	}

	std::string path_;
	OutputFile file_;
	std::string fourcc_;
	cv::VideoWriter writer_;
	cv::Mat buffer_;
	ErrorText error_;
	int width_ = 0, height_ = 0;
	std::int64_t written_ = 0;
};

// Why pattern is not a frame file name with exactly one integer conversion (%d, %06d) in its
// file name and no other '%'; empty when it is one.
std::string framePatternProblem(const std::string &pattern)
{
	constexpr std::size_t kMaxWidth = 20; // past any frame number
	const std::size_t nameStart = pattern.rfind('/') == std::string::npos ? 0 : pattern.rfind('/') + 1;
	int conversions = 0;
	for (std::size_t i = 0; i < pattern.size(); ++i) {
		if (pattern[i] != '%')
			continue;
		std::size_t j = i + 1;
		while (j < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[j]))))
			++j;
		if (j >= pattern.size() || pattern[j] != 'd')
			return "a PNG sequence needs one number field such as %06d, and no other '%'";
		if (i < nameStart)
			return "the number field must be in the file name, not in the folder";
		// Leading zeros are a flag, the rest the width.
		std::size_t w = i + 1;
		while (w < j && pattern[w] == '0')
			++w;
		if (j - w > 2 || (j > w && std::stoul(pattern.substr(w, j - w)) > kMaxWidth))
			return "number width " + pattern.substr(w, j - w) + " is too wide (at most " + std::to_string(kMaxWidth) + ")";
		++conversions;
		i = j;
	}
	return conversions == 1 ? std::string() : "a PNG sequence needs one number field such as %06d";
}

// Each frame is encoded into memory, written to a temporary file of the sink's own in the folder
// (created with O_EXCL | O_NOFOLLOW) and renamed to its name: a frame file is there whole or not at
// all, and nothing planted in the folder is written through.
class PngSequenceSink final : public VideoSink
{
public:
	explicit PngSequenceSink(std::string pattern) : pattern_(std::move(pattern))
	{
		if (!pattern_.empty() && pattern_.back() == '/') {
			pattern_ += "frame_%06d.png";
			createFolder_ = true;
		}
	}

	Status open(const SinkFormat &format) override
	{
		if (const std::string problem = framePatternProblem(pattern_); !problem.empty())
			return invalidArgument("output '" + pattern_ + "': " + problem);
		// "out/" names a folder to fill: make it (one level, inside a folder that exists).
		const fs::path folder = fs::path(pattern_).parent_path();
		std::error_code ec;
		if (createFolder_ && !fs::exists(folder, ec) &&
		    fs::is_directory(folder.parent_path().empty() ? "." : folder.parent_path(), ec) && !fs::create_directory(folder, ec) &&
		    ec)
			return ioError("output '" + pattern_ + "': cannot make the folder '" + folder.string() +
				       "': " + describeFileError(ec.value()));
		MOODCAM_TRY(checkWritableFolder("output", pattern_, folder));
		// The longest name a frame can have: the widest number an int formats to.
		char longest[kMaxPath];
		const int length = std::snprintf(longest, sizeof(longest), pattern_.c_str(), INT_MIN);
		const std::string base = fs::path(pattern_).filename().string();
		char longestName[kMaxPath];
		const int nameLength = std::snprintf(longestName, sizeof(longestName), base.c_str(), INT_MIN);
		if (length < 0 || static_cast<std::size_t>(length) + 32 >= kMaxPath || nameLength < 0 || nameLength > NAME_MAX)
			return invalidArgument("output '" + pattern_ + "': path is too long");
		auto lock = OutputLock::acquire("output", pattern_);
		if (!lock)
			return lock.status();
		lock_ = std::move(*lock);
		temp_ = ((folder.empty() ? fs::path(".") : folder) / (".moodcam-" + std::to_string(::getpid()) + ".png.tmp")).string();
		::unlink(temp_.c_str()); // left by a killed run of ours with the same pid; each frame's is renamed or removed
		try {
			encoded_.reserve(static_cast<std::size_t>(format.width) * static_cast<std::size_t>(format.height) * 3 + 4096);
		} catch (const std::exception &) {
			return ioError("output '" + pattern_ + "': out of memory for a " + std::to_string(format.width) + "x" +
				       std::to_string(format.height) + " frame");
		}
		return Status::ok();
	}

	bool write(const ImageView &frame) noexcept override
	{
		if (!lock_.held()) {
			error_.set("output '%s': not open", pattern_.c_str());
			return false;
		}
		char name[kMaxPath];
		const int length = std::snprintf(name, sizeof(name), pattern_.c_str(), static_cast<int>(index_));
		if (length < 0 || static_cast<std::size_t>(length) >= sizeof(name)) {
			error_.set("output '%s': file name for frame %lld is too long", pattern_.c_str(), static_cast<long long>(index_));
			return false;
		}
		cv::Mat bgr;
		if (!asBgr(frame, buffer_, bgr)) {
			error_.set("output '%s': cannot convert %s frame", name, pixelFormatName(frame.format));
			return false;
		}
		bool ok = false;
		try {
			ok = cv::imencode(".png", bgr, encoded_);
		} catch (const std::exception &) {
			ok = false;
		}
		if (!ok) {
			error_.set("output '%s': cannot encode PNG", name);
			return false;
		}
		if (!writeWhole(name))
			return false;
		++index_;
		return true;
	}
	const char *lastError() const noexcept override { return error_.c_str(); }
	Status close() override
	{
		lock_.release();
		return Status::ok();
	}
	std::string description() const override { return "PNG sequence '" + pattern_ + "'"; }

private:
	bool writeWhole(const char *name) noexcept
	{
		const int fd =
			retryOnEintr([&] { return ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666); });
		if (fd < 0) {
			error_.set("output '%s': cannot create '%s': %s", name, temp_.c_str(), describeErrno(errno));
			return false;
		}
		std::size_t done = 0;
		while (done < encoded_.size()) {
			const ssize_t n = retryOnEintr([&] { return ::write(fd, encoded_.data() + done, encoded_.size() - done); });
			if (n <= 0) {
				error_.set("output '%s': cannot write: %s", name, describeErrno(n < 0 ? errno : ENOSPC));
				::close(fd);
				::unlink(temp_.c_str());
				return false;
			}
			done += static_cast<std::size_t>(n);
		}
		if (::close(fd) != 0 || ::rename(temp_.c_str(), name) != 0) {
			error_.set("output '%s': cannot write: %s", name, describeErrno(errno));
			::unlink(temp_.c_str());
			return false;
		}
		return true;
	}
	static const char *describeErrno(int error) noexcept
	{
		const char *words = fileErrorWords(error);
		return words ? words : "write error";
	}

	static constexpr std::size_t kMaxPath = 4096;
	std::string pattern_, temp_;
	bool createFolder_ = false;
	OutputLock lock_;
	cv::Mat buffer_;
	std::vector<uchar> encoded_;
	ErrorText error_;
	std::int64_t index_ = 0;
};

} // namespace

std::unique_ptr<VideoSink> makeVideoFileSink(const std::string &path, const std::string &fourcc)
{
	return std::make_unique<VideoFileSink>(path, fourcc);
}

std::unique_ptr<VideoSink> makePngSequenceSink(const std::string &pattern) { return std::make_unique<PngSequenceSink>(pattern); }

} // namespace moodcam
