// File inputs through OpenCV: decode into a reused BGR buffer, resize if asked, convert into the slot.
#include "platform/file/file_sources.hpp"

#include "core/base/color_convert.hpp"
#include "platform/file/cv_view.hpp"
#include "platform/file/file_names.hpp"
#include "platform/file/frame_fitter.hpp"
#include "platform/file/image_header.hpp"
#include "platform/file/output_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

namespace moodcam {

namespace fs = std::filesystem;

namespace {

// "input 'x': " + why the path cannot be a file we read.
Status checkReadableFile(const std::string &what, const std::string &path)
{
	std::error_code ec;
	const auto st = fs::status(path, ec);
	if (ec || !fs::exists(st))
		return notFound(what + " '" + path + "': no such file");
	if (fs::is_directory(st))
		return invalidArgument(what + " '" + path + "': is a folder, expected a file");
	if (fs::file_size(path, ec) == 0)
		return invalidArgument(what + " '" + path + "': file is empty");
	const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
	if (fd < 0)
		return ioError(what + " '" + path + "': cannot open for reading: " + describeFileError(errno));
	::close(fd);
	return Status::ok();
}

// Decoded pixels we can turn into frames: 8-bit grey, BGR or BGRA.
Status checkDecodedPixels(const std::string &path, const cv::Mat &m)
{
	if (m.depth() != CV_8U)
		return invalidArgument("input '" + path + "': " + std::to_string(8 * m.elemSize1()) +
				       "-bit samples are not supported, expected 8-bit");
	if (m.channels() != 1 && m.channels() != 3 && m.channels() != 4)
		return invalidArgument("input '" + path + "': " + std::to_string(m.channels()) +
				       " channels are not supported, expected grey, colour or colour with alpha");
	return Status::ok();
}

// Shared tail of every file source: a decoded frame of grey, BGR or BGRA pixels to dst's size
// (as input.fit says) and format.
class DecodedFitter
{
public:
	explicit DecodedFitter(FrameFit mode) : fitter_(mode) {}

	bool fit(cv::Mat &decoded, const ImageView &dst, ErrorText &error, const std::string &name) noexcept
	{
		if (decoded.depth() != CV_8U || (decoded.channels() != 1 && decoded.channels() != 3 && decoded.channels() != 4)) {
			error.set("input '%s': frame with %d channels of %d-bit samples, expected 8-bit grey or colour", name.c_str(),
				  decoded.channels(), static_cast<int>(8 * decoded.elemSize1()));
			return false;
		}
		try {
			cv::Mat *src = &decoded;
			if (decoded.channels() != 3) {
				cv::cvtColor(decoded, bgr_, decoded.channels() == 1 ? cv::COLOR_GRAY2BGR : cv::COLOR_BGRA2BGR);
				src = &bgr_;
			}
			if (!fitter_.fit(bgrViewOf(*src), dst)) {
				error.set("input '%s': cannot bring a %dx%d frame to %dx%d %s", name.c_str(), src->cols, src->rows,
					  dst.width, dst.height, pixelFormatName(dst.format));
				return false;
			}
		} catch (const std::exception &e) {
			error.set("input '%s': %s", name.c_str(), e.what());
			return false;
		}
		return true;
	}

private:
	FrameFitter fitter_;
	cv::Mat bgr_;
};

// cv::VideoCapture::read, with OpenCV's exceptions turned into a failed read.
bool readFrame(cv::VideoCapture &capture, cv::Mat &frame) noexcept
{
	try {
		return capture.read(frame) && !frame.empty();
	} catch (const std::exception &) {
		return false;
	}
}

// cv::imread, with OpenCV's exceptions (oversized or malformed headers) turned into an empty image.
cv::Mat readImage(const std::string &path) noexcept
{
	try {
		return cv::imread(path, cv::IMREAD_UNCHANGED);
	} catch (const std::exception &) {
		return {};
	}
}

void pickSize(const FileSourceOptions &options, int nativeW, int nativeH, SourceInfo &info)
{
	info.width = options.width > 0 ? options.width : nativeW;
	info.height = options.height > 0 ? options.height : nativeH;
}

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// What every file source keeps: its path and options, what it reports, and the fitter.
class FileSource : public CameraSource
{
public:
	FileSource(std::string path, FileSourceOptions options) : path_(std::move(path)), options_(options), fitter_(options.fit) {}
	const SourceInfo &info() const noexcept override { return info_; }
	const char *lastError() const noexcept override { return error_.c_str(); }

protected:
	std::string path_;
	FileSourceOptions options_;
	SourceInfo info_;
	ErrorText error_;
	DecodedFitter fitter_;
	std::int64_t delivered_ = 0;
};

class VideoFileSource final : public FileSource
{
public:
	using FileSource::FileSource;

	Status open() override
	{
		MOODCAM_TRY(checkReadableFile("input", path_));
		bool opened = false;
		try {
			opened = capture_.open(path_, cv::CAP_FFMPEG) && capture_.isOpened();
		} catch (const std::exception &) {
			opened = false;
		}
		if (!opened)
			return invalidArgument("input '" + path_ + "': cannot open as a video (truncated, corrupt or not a video)");
		// Decode the first frame now, so a file that opens but does not decode fails here.
		if (!readFrame(capture_, frame_))
			return invalidArgument("input '" + path_ + "': no decodable frame (truncated or corrupt video)");
		havePending_ = true;
		const double fps = capture_.get(cv::CAP_PROP_FPS);
		info_.fps = std::isfinite(fps) && fps > 0 ? fps : options_.fps;
		const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
		containerFrames_ = std::isfinite(count) && count > 0 ? static_cast<std::int64_t>(count) : -1;
		// Only these containers store a frame count; for others (.mkv, .webm) OpenCV estimates it
		// from the duration, which is no ground to call a file truncated.
		const std::string ext = lowerExtension(path_);
		countIsStored_ = ext == ".avi" || ext == ".mp4" || ext == ".mov" || ext == ".m4v";
		info_.frameCount = containerFrames_;
		if (options_.frames > 0 && (info_.frameCount < 0 || options_.frames < info_.frameCount))
			info_.frameCount = options_.frames;
		pickSize(options_, frame_.cols, frame_.rows, info_);
		info_.live = false;
		info_.description = "video '" + path_ + "' " + sizeText(frame_.cols, frame_.rows) + " @" +
				    std::to_string(static_cast<int>(std::lround(info_.fps))) + " fps" +
				    (containerFrames_ > 0 ? ", " + std::to_string(containerFrames_) + " frames" : "");
		return Status::ok();
	}

	ReadResult read(const ImageView &dst) noexcept override
	{
		if (options_.frames > 0 && delivered_ >= options_.frames)
			return ReadResult::End;
		if (!havePending_) {
			if (!readFrame(capture_, frame_)) {
				// A container that promised more frames than decode is a truncated file. One frame of
				// slack: some containers round their count.
				if (countIsStored_ && containerFrames_ > 0 && delivered_ + 1 < containerFrames_) {
					error_.set("input '%s': truncated or corrupt: decoding stopped after %lld of %lld frames",
						   path_.c_str(), static_cast<long long>(delivered_),
						   static_cast<long long>(containerFrames_));
					return ReadResult::Error;
				}
				return ReadResult::End;
			}
		}
		havePending_ = false;
		if (!fitter_.fit(frame_, dst, error_, path_))
			return ReadResult::Error;
		++delivered_;
		return ReadResult::Frame;
	}

private:
	cv::VideoCapture capture_;
	cv::Mat frame_;
	bool havePending_ = false;
	std::int64_t containerFrames_ = -1;
	bool countIsStored_ = false;
};

// Whether the header declares more than the pipeline takes; the words go into error.
bool tooLarge(const char *path, ErrorText &error) noexcept
{
	int w = 0, h = 0;
	if (!imageSizeFromHeader(path, w, h) || (w <= kMaxImageSide && h <= kMaxImageSide))
		return false;
	error.set("input '%s': image is %dx%d, larger than %dx%d; scale it down first", path, w, h, kMaxImageSide, kMaxImageSide);
	return true;
}

Status decodeImage(const std::string &path, cv::Mat &out)
{
	MOODCAM_TRY(checkReadableFile("input", path));
	if (ErrorText error; tooLarge(path.c_str(), error))
		return invalidArgument(error.c_str());
	out = readImage(path);
	if (out.empty())
		return invalidArgument("input '" + path + "': cannot decode as an image (truncated, corrupt or unknown format)");
	return checkDecodedPixels(path, out);
}

class StillImageSource final : public FileSource
{
public:
	using FileSource::FileSource;

	Status open() override
	{
		MOODCAM_TRY(decodeImage(path_, image_));
		pickSize(options_, image_.cols, image_.rows, info_);
		info_.fps = options_.fps;
		info_.live = false;
		info_.frameCount = options_.frames > 0 ? options_.frames : -1;
		info_.description = "image '" + path_ + "' " + sizeText(image_.cols, image_.rows) + " x " +
				    (options_.frames > 0 ? std::to_string(options_.frames) : std::string("endless"));
		return Status::ok();
	}
	ReadResult read(const ImageView &dst) noexcept override
	{
		if (options_.frames > 0 && delivered_ >= options_.frames)
			return ReadResult::End;
		if (!fitter_.fit(image_, dst, error_, path_))
			return ReadResult::Error;
		++delivered_;
		return ReadResult::Frame;
	}

private:
	cv::Mat image_;
};

class ImageFolderSource final : public FileSource
{
public:
	using FileSource::FileSource;

	Status open() override
	{
		std::error_code ec;
		if (!fs::is_directory(path_, ec))
			return notFound("input '" + path_ + "': no such folder");
		for (fs::directory_iterator it(path_, ec), end; !ec && it != end; it.increment(ec))
			if (std::error_code entryError; it->is_regular_file(entryError) && isImagePath(it->path().string()))
				files_.push_back(it->path().string());
		if (ec)
			return ioError("input '" + path_ + "': cannot list folder: " + ec.message());
		if (files_.empty())
			return invalidArgument("input '" + path_ + "': folder holds no images (.png, .jpg, ...)");
		std::sort(files_.begin(), files_.end());
		cv::Mat first;
		MOODCAM_TRY(decodeImage(files_[0], first));
		pickSize(options_, first.cols, first.rows, info_);
		nativeW_ = first.cols;
		nativeH_ = first.rows;
		info_.fps = options_.fps;
		info_.live = false;
		info_.frameCount = static_cast<std::int64_t>(files_.size());
		if (options_.frames > 0 && options_.frames < info_.frameCount)
			info_.frameCount = options_.frames;
		info_.description =
			"folder '" + path_ + "' " + std::to_string(files_.size()) + " images " + sizeText(first.cols, first.rows);
		return Status::ok();
	}
	ReadResult read(const ImageView &dst) noexcept override
	{
		if (next_ >= static_cast<std::size_t>(info_.frameCount))
			return ReadResult::End;
		const std::string &file = files_[next_++];
		if (tooLarge(file.c_str(), error_))
			return ReadResult::Error;
		image_ = readImage(file);
		if (image_.empty()) {
			if (::access(file.c_str(), R_OK) != 0) { // the cause, not the decoder's failure
				const char *words = fileErrorWords(errno);
				error_.set("input '%s': cannot open for reading: %s", file.c_str(), words ? words : "read error");
			} else {
				error_.set("input '%s': cannot decode as an image (truncated, corrupt or unknown format)", file.c_str());
			}
			return ReadResult::Error;
		}
		if (options_.width == 0 && (image_.cols != nativeW_ || image_.rows != nativeH_)) {
			error_.set("input '%s': image is %dx%d, the folder's first image is %dx%d", file.c_str(), image_.cols, image_.rows,
				   nativeW_, nativeH_);
			return ReadResult::Error;
		}
		if (!fitter_.fit(image_, dst, error_, file))
			return ReadResult::Error;
		return ReadResult::Frame;
	}

private:
	std::vector<std::string> files_;
	std::size_t next_ = 0;
	int nativeW_ = 0, nativeH_ = 0;
	cv::Mat image_;
};

} // namespace

std::unique_ptr<CameraSource> makeVideoFileSource(const std::string &path, const FileSourceOptions &options)
{
	return std::make_unique<VideoFileSource>(path, options);
}
std::unique_ptr<CameraSource> makeStillImageSource(const std::string &path, const FileSourceOptions &options)
{
	return std::make_unique<StillImageSource>(path, options);
}
std::unique_ptr<CameraSource> makeImageFolderSource(const std::string &path, const FileSourceOptions &options)
{
	return std::make_unique<ImageFolderSource>(path, options);
}

} // namespace moodcam
