// File outputs through OpenCV: a video file or numbered PNG files.
#include "platform/file/file_sinks.hpp"

#include "core/base/color_convert.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

namespace moodcam {

namespace fs = std::filesystem;

namespace {

// The folder a file will be written into must exist and take a file.
Status checkWritableFolder(const std::string &what, const std::string &path, const fs::path &folder)
{
	std::error_code ec;
	const fs::path dir = folder.empty() ? fs::path(".") : folder;
	const auto st = fs::status(dir, ec);
	if (ec || !fs::exists(st))
		return notFound(what + " '" + path + "': folder '" + dir.string() + "' does not exist");
	if (!fs::is_directory(st))
		return invalidArgument(what + " '" + path + "': '" + dir.string() + "' is not a folder");
	const fs::path probe = dir / ".moodcam-write-test";
	{
		std::ofstream f(probe);
		if (!f)
			return ioError(what + " '" + path + "': folder '" + dir.string() + "' is not writable");
	}
	fs::remove(probe, ec);
	return Status::ok();
}

// A BGR888 frame for OpenCV: the input itself when it is BGR888, otherwise converted into buffer.
bool asBgr(const ImageView &frame, cv::Mat &buffer, cv::Mat &out) noexcept
{
	if (frame.format == PixelFormat::Bgr888) {
		out = cv::Mat(frame.height, frame.width, CV_8UC3, frame.planes[0], frame.strides[0]);
		return true;
	}
	try {
		buffer.create(frame.height, frame.width, CV_8UC3); // once: later frames reuse it
	} catch (const std::exception &) {
		return false;
	}
	ImageView dst;
	dst.planes[0] = buffer.data;
	dst.strides[0] = buffer.step[0];
	dst.width = frame.width;
	dst.height = frame.height;
	dst.format = PixelFormat::Bgr888;
	if (!convertImage(frame, dst))
		return false;
	out = buffer;
	return true;
}

class VideoFileSink final : public VideoSink
{
public:
	VideoFileSink(std::string path, std::string fourcc) : path_(std::move(path)), fourcc_(std::move(fourcc)) {}
	~VideoFileSink() override { (void)close(); }

	Status open(const SinkFormat &format) override
	{
		if (fourcc_.size() != 4)
			return invalidArgument("output '" + path_ + "': codec '" + fourcc_ + "' must be four characters (e.g. mp4v)");
		MOODCAM_TRY(checkWritableFolder("output", path_, fs::path(path_).parent_path()));
		const int code = cv::VideoWriter::fourcc(fourcc_[0], fourcc_[1], fourcc_[2], fourcc_[3]);
		if (!writer_.open(path_, cv::CAP_FFMPEG, code, format.fps, cv::Size(format.width, format.height), true) ||
		    !writer_.isOpened())
			return ioError("output '" + path_ + "': cannot open a '" + fourcc_ +
				       "' video writer (unknown container or codec?)");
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

	Status close() override
	{
		if (!writer_.isOpened())
			return Status::ok();
		writer_.release();
		if (written_ == 0)
			return Status::ok();
		// VideoWriter reports no write errors: read the finished file's frame count back instead.
		std::error_code ec;
		if (fs::file_size(path_, ec) == 0 || ec)
			return ioError("output '" + path_ + "': video is empty after writing " + std::to_string(written_) +
				       " frames (disk full?)");
		std::int64_t stored = -1;
		try {
			cv::VideoCapture check(path_, cv::CAP_FFMPEG);
			if (check.isOpened())
				stored = static_cast<std::int64_t>(check.get(cv::CAP_PROP_FRAME_COUNT));
		} catch (const std::exception &) {
			stored = -1;
		}
		if (stored < 0)
			return ioError("output '" + path_ + "': the finished video cannot be read back (disk full or write error?)");
		// One frame of slack: containers without a stored count (.mkv) estimate it from the duration.
		if (stored + 1 < written_)
			return ioError("output '" + path_ + "': the video holds " + std::to_string(stored) + " of " +
				       std::to_string(written_) + " frames written (disk full or write error?)");
		return Status::ok();
	}
	std::string description() const override { return "video '" + path_ + "' (" + fourcc_ + ")"; }

private:
	std::string path_;
	std::string fourcc_;
	cv::VideoWriter writer_;
	cv::Mat buffer_;
	ErrorText error_;
	int width_ = 0, height_ = 0;
	std::int64_t written_ = 0;
};

// True when pattern holds exactly one integer conversion (%d, %06d, ...) and no other '%'.
bool validFramePattern(const std::string &pattern)
{
	int conversions = 0;
	for (std::size_t i = 0; i < pattern.size(); ++i) {
		if (pattern[i] != '%')
			continue;
		std::size_t j = i + 1;
		while (j < pattern.size() && (std::isdigit(static_cast<unsigned char>(pattern[j]))))
			++j;
		if (j >= pattern.size() || pattern[j] != 'd')
			return false;
		++conversions;
		i = j;
	}
	return conversions == 1;
}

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

	Status open(const SinkFormat &) override
	{
		if (!validFramePattern(pattern_))
			return invalidArgument("output '" + pattern_ + "': a PNG sequence needs one number field such as %06d");
		// "out/" names a folder to fill: make it (one level, inside a folder that exists).
		const fs::path folder = fs::path(pattern_).parent_path();
		std::error_code ec;
		if (createFolder_ && !fs::exists(folder, ec) &&
		    fs::is_directory(folder.parent_path().empty() ? "." : folder.parent_path(), ec))
			fs::create_directory(folder, ec);
		MOODCAM_TRY(checkWritableFolder("output", pattern_, fs::path(pattern_).parent_path()));
		if (pattern_.size() + 24 >= kMaxPath)
			return invalidArgument("output '" + pattern_ + "': path is too long");
		name_.reserve(kMaxPath);
		return Status::ok();
	}

	bool write(const ImageView &frame) noexcept override
	{
		char name[kMaxPath];
		const int length = std::snprintf(name, sizeof(name), pattern_.c_str(), static_cast<int>(index_));
		if (length < 0 || static_cast<std::size_t>(length) >= sizeof(name)) {
			error_.set("output '%s': file name for frame %lld is too long", pattern_.c_str(), static_cast<long long>(index_));
			return false;
		}
		name_.assign(name); // fits the capacity reserved in open(): no allocation here
		cv::Mat bgr;
		if (!asBgr(frame, buffer_, bgr)) {
			error_.set("output '%s': cannot convert %s frame", name, pixelFormatName(frame.format));
			return false;
		}
		bool ok = false;
		try {
			ok = cv::imwrite(name_, bgr);
		} catch (const std::exception &) {
			ok = false;
		}
		if (!ok) {
			error_.set("output '%s': cannot write PNG", name);
			return false;
		}
		++index_;
		return true;
	}
	const char *lastError() const noexcept override { return error_.c_str(); }
	Status close() override { return Status::ok(); }
	std::string description() const override { return "PNG sequence '" + pattern_ + "'"; }

private:
	static constexpr std::size_t kMaxPath = 4096;
	std::string pattern_;
	std::string name_;
	bool createFolder_ = false;
	cv::Mat buffer_;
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
