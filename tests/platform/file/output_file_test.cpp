// Outputs never lose what was there: a failed run keeps the old file, a second writer is refused,
// nothing planted in the folder is written through, and an output that is the input is refused.
// Inputs are bounded: an image declaring more than the pipeline takes is refused from its header.
#include "platform/file/file_identity.hpp"
#include "platform/file/file_sinks.hpp"
#include "platform/file/file_sources.hpp"
#include "platform/file/image_header.hpp"
#include "platform/file/output_file.hpp"

#include "tests/support/cv_images.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace moodcam;
using moodcam::test::matOf;
using moodcam::test::TempDir;

namespace {

namespace fs = std::filesystem;

std::string bytesOf(const fs::path &p)
{
	std::ifstream in(p, std::ios::binary);
	std::stringstream s;
	s << in.rdbuf();
	return s.str();
}

// n frames of 64×48 into a video sink already made; false on any failure.
bool writeFrames(VideoSink &sink, int n)
{
	if (!sink.open({ 64, 48, 25 }))
		return false;
	OwnedImage frame(PixelFormat::Bgr888, 64, 48);
	for (int i = 0; i < n; ++i) {
		matOf(frame).setTo(cv::Scalar(10 * i, 80, 160));
		if (!sink.write(frame.view()))
			return false;
	}
	return true;
}

int framesIn(const fs::path &video)
{
	cv::VideoCapture cap(video.string(), cv::CAP_FFMPEG);
	cv::Mat m;
	int n = 0;
	while (cap.isOpened() && cap.read(m))
		++n;
	return n;
}

// Files the outputs leave behind in a folder: temporary files and locks.
int leftovers(const fs::path &dir)
{
	int n = 0;
	for (const auto &e : fs::directory_iterator(dir))
		n += e.path().filename().string().find(".moodcam-") != std::string::npos;
	return n;
}

} // namespace

TEST(OutputFile, AFailedOrEmptyVideoRunLeavesTheOldFile)
{
	TempDir dir;
	const fs::path out = dir / "out.mp4";
	{
		auto first = makeVideoFileSink(out, "mp4v");
		ASSERT_TRUE(writeFrames(*first, 30));
		ASSERT_TRUE(first->close());
	}
	const std::string before = bytesOf(out);
	ASSERT_EQ(framesIn(out), 30);

	{ // destroyed unclosed, as when set-up fails after the output opened
		auto sink = makeVideoFileSink(out, "mp4v");
		ASSERT_TRUE(writeFrames(*sink, 2));
	}
	EXPECT_EQ(bytesOf(out), before) << "an unclosed run replaced the old video";
	{ // opened and closed with no frame (stopped before the first one)
		auto sink = makeVideoFileSink(out, "mp4v");
		ASSERT_TRUE(sink->open({ 64, 48, 25 }));
		EXPECT_TRUE(sink->close());
	}
	EXPECT_EQ(bytesOf(out), before) << "a run without frames replaced the old video";
	{ // a run that failed after some frames
		auto sink = makeVideoFileSink(out, "mp4v");
		ASSERT_TRUE(writeFrames(*sink, 5));
		EXPECT_TRUE(sink->closeAfterFailure());
	}
	EXPECT_EQ(bytesOf(out), before) << "a failed run replaced the old video";
	EXPECT_EQ(leftovers(dir.path()), 0);

	{ // a run that succeeds replaces it whole
		auto sink = makeVideoFileSink(out, "mp4v");
		ASSERT_TRUE(writeFrames(*sink, 5));
		EXPECT_TRUE(sink->close());
	}
	EXPECT_EQ(framesIn(out), 5);
	EXPECT_EQ(leftovers(dir.path()), 0);
}

TEST(OutputFile, ANewFileKeepsWhatAFailedRunWrote)
{
	TempDir dir;
	const fs::path out = dir / "new.mkv";
	{
		auto sink = makeVideoFileSink(out, "FFV1");
		ASSERT_TRUE(writeFrames(*sink, 6));
		EXPECT_TRUE(sink->closeAfterFailure());
	}
	EXPECT_EQ(framesIn(out), 6) << "nothing was there before: the frames written are the user's";
	EXPECT_EQ(leftovers(dir.path()), 0);
}

TEST(OutputFile, AReplacedFileKeepsItsMode)
{
	TempDir dir;
	const fs::path out = dir / "out.avi";
	std::ofstream(out) << "old";
	ASSERT_EQ(::chmod(out.c_str(), 0640), 0);
	auto sink = makeVideoFileSink(out, "MJPG");
	ASSERT_TRUE(writeFrames(*sink, 3));
	ASSERT_TRUE(sink->close());
	struct stat st {};
	ASSERT_EQ(::stat(out.c_str(), &st), 0);
	EXPECT_EQ(st.st_mode & 07777, 0640u);
	EXPECT_EQ(framesIn(out), 3);
}

TEST(OutputFile, ASecondWriterOfTheSameOutputIsRefused)
{
	TempDir dir;
	auto first = makeVideoFileSink(dir / "out.mp4", "mp4v");
	ASSERT_TRUE(writeFrames(*first, 3));
	const Status second = makeVideoFileSink(dir / "out.mp4", "mp4v")->open({ 64, 48, 25 });
	EXPECT_FALSE(second);
	EXPECT_NE(second.message().find("in use by another moodcam"), std::string::npos) << second.message();
	auto frames = makePngSequenceSink(dir / "png/");
	ASSERT_TRUE(frames->open({ 64, 48, 25 }));
	const Status third = makePngSequenceSink(dir / "png/")->open({ 64, 48, 25 });
	EXPECT_NE(third.message().find("in use by another moodcam"), std::string::npos) << third.message();
	ASSERT_TRUE(first->close());
	ASSERT_TRUE(frames->close());
	EXPECT_EQ(framesIn(dir / "out.mp4"), 3) << "the refused writer touched the first one's video";
	// Released with the run: the next one may write.
	auto next = makeVideoFileSink(dir / "out.mp4", "mp4v");
	EXPECT_TRUE(writeFrames(*next, 1));
	EXPECT_TRUE(next->close());
	EXPECT_TRUE(makePngSequenceSink(dir / "png/")->open({ 64, 48, 25 }));
}

TEST(OutputFile, NothingPlantedInTheFolderIsWrittenThrough)
{
	TempDir dir;
	fs::create_directory(dir / "outside");
	fs::create_directory(dir / "out");
	const fs::path victim = dir / "outside/victim.txt";
	std::ofstream(victim) << "keep";
	// Where the folder was probed, where a lock and a frame go, and the video itself.
	for (const char *name : { ".moodcam-write-test", ".b.mp4.moodcam-lock", "frame_000000.png", "b.mp4" })
		fs::create_symlink(victim, fs::path(dir / "out") / name);
	auto video = makeVideoFileSink(dir / "out/b.mp4", "mp4v");
	const bool videoOk = writeFrames(*video, 2) && video->close();
	auto png = makePngSequenceSink(dir / "out/");
	const bool pngOk = writeFrames(*png, 2) && png->close();
	EXPECT_EQ(bytesOf(victim), "keep");
	// The lock is a symbolic link: refused, not followed.
	EXPECT_FALSE(videoOk);
	fs::remove(dir / "out/.b.mp4.moodcam-lock");
	auto again = makeVideoFileSink(dir / "out/b.mp4", "mp4v");
	EXPECT_TRUE(writeFrames(*again, 2) && again->close());
	EXPECT_TRUE(pngOk);
	EXPECT_EQ(bytesOf(victim), "keep");
	// The links at the outputs' names were replaced by the outputs, not written through.
	EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir / "out/b.mp4")));
	EXPECT_EQ(framesIn(dir / "out/b.mp4"), 2);
	EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(dir / "out/frame_000000.png")));
	EXPECT_FALSE(cv::imread(dir / "out/frame_000001.png").empty());
}

TEST(OutputFile, PngFramesAreReplacedWhole)
{
	TempDir dir;
	fs::create_directory(dir / "out");
	std::ofstream(dir / "out/frame_000000.png") << "not a png";
	auto png = makePngSequenceSink(dir / "out/");
	ASSERT_TRUE(writeFrames(*png, 1));
	ASSERT_TRUE(png->close());
	const cv::Mat m = cv::imread(dir / "out/frame_000000.png");
	ASSERT_FALSE(m.empty());
	EXPECT_EQ(m.cols, 64);
	EXPECT_EQ(leftovers(dir / "out"), 0);
}

TEST(OutputFile, AFramePatternTooWideIsRefusedAtOnce)
{
	TempDir dir;
	const auto start = std::chrono::steady_clock::now();
	const Status s = makePngSequenceSink(dir / "f_%0999999999d.png")->open({ 32, 32, 30 });
	const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start).count();
	EXPECT_NE(s.message().find("too wide"), std::string::npos) << s.message();
	EXPECT_LT(ms, 1000);
	EXPECT_NE(makePngSequenceSink(dir / "f_%021d.png")->open({ 32, 32, 30 }).message().find("too wide"), std::string::npos);
	EXPECT_TRUE(makePngSequenceSink(dir / "f_%020d.png")->open({ 32, 32, 30 }));
	const Status inFolder = makePngSequenceSink(dir / "d%03d/f.png")->open({ 32, 32, 30 });
	EXPECT_NE(inFolder.message().find("in the file name"), std::string::npos) << inFolder.message();
}

// The permission cases need a user the files are closed to: as root (CI), a child process that
// has given up root runs them; its exit code is the number of checks that failed.
TEST(OutputFile, ErrorsNameTheCause)
{
	EXPECT_EQ(describeFileError(EACCES), "permission denied");
	EXPECT_EQ(describeFileError(EROFS), "read-only file system");
	EXPECT_EQ(describeFileError(ENOSPC), "no space left on the device");
	EXPECT_EQ(describeFileError(ENOENT), "no such file or folder");
	TempDir dir;
	ASSERT_EQ(::chmod(dir.path().c_str(), 0755), 0);
	fs::create_directory(dir / "ro");
	fs::create_directory(dir / "in");
	ASSERT_TRUE(cv::imwrite(dir / "in/000.png", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))));
	ASSERT_TRUE(cv::imwrite(dir / "in/001.png", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))));
	ASSERT_TRUE(cv::imwrite(dir / "closed.png", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))));
	for (const char *closed : { "closed.png", "in/001.png" })
		ASSERT_EQ(::chmod((dir / closed).c_str(), 0), 0);
	ASSERT_EQ(::chmod((dir / "ro").c_str(), 0555), 0);
	const auto checks = [&]() {
		int failed = 0;
		const auto expect = [&](const std::string &message, const char *words) {
			if (message.find(words) == std::string::npos) {
				std::fprintf(stderr, "expected '%s' in: %s\n", words, message.c_str());
				++failed;
			}
		};
		expect(makeVideoFileSink(dir / "ro/out.mp4", "mp4v")->open({ 32, 32, 30 }).message(), "permission denied");
		expect(makePngSequenceSink(dir / "ro/%03d.png")->open({ 32, 32, 30 }).message(), "permission denied");
		expect(makePngSequenceSink(dir / "ro/new/")->open({ 32, 32, 30 }).message(), "permission denied");
		expect(makeStillImageSource(dir / "closed.png", {})->open().message(), "permission denied");
		auto folder = makeImageFolderSource(dir / "in", {});
		if (!folder->open()) {
			++failed;
		} else {
			OwnedImage frame(PixelFormat::Bgr888, 16, 16);
			failed += folder->read(frame.view()) != ReadResult::Frame;
			failed += folder->read(frame.view()) != ReadResult::Error;
			expect(folder->lastError(), "cannot open for reading: permission denied");
		}
		return failed;
	};
	if (::geteuid() != 0) {
		EXPECT_EQ(checks(), 0);
		return;
	}
	const pid_t child = ::fork();
	ASSERT_GE(child, 0);
	if (child == 0) {
		if (::setgid(65534) != 0 || ::setuid(65534) != 0)
			::_exit(100);
		::_exit(checks());
	}
	int status = 0;
	ASSERT_EQ(::waitpid(child, &status, 0), child);
	ASSERT_TRUE(WIFEXITED(status));
	if (WEXITSTATUS(status) == 100)
		GTEST_SKIP() << "cannot become another user here";
	EXPECT_EQ(WEXITSTATUS(status), 0) << "checks failed as user 65534 (see above)";
}

TEST(FileIdentity, FramePatternsMatchTheNamesTheyMake)
{
	EXPECT_TRUE(matchesFramePattern("frame_000012.png", "frame_%06d.png"));
	EXPECT_TRUE(matchesFramePattern("7.png", "%d.png"));
	EXPECT_FALSE(matchesFramePattern("frame_.png", "frame_%06d.png"));
	EXPECT_FALSE(matchesFramePattern("frame_00a012.png", "frame_%06d.png"));
	EXPECT_FALSE(matchesFramePattern("me.png", "frame_%06d.png"));
	EXPECT_FALSE(matchesFramePattern("frame_000012.jpg", "frame_%06d.png"));
}

TEST(FileIdentity, AnOutputThatIsTheInputIsRefused)
{
	TempDir dir;
	const fs::path clip = dir / "a.mp4";
	std::ofstream(clip) << "video";
	fs::create_hard_link(clip, dir / "hard.mp4");
	fs::create_symlink(clip, dir / "soft.mp4");
	for (const char *out : { "a.mp4", "hard.mp4", "soft.mp4" }) {
		const Status s = checkOutputIsNotInput(clip, dir / out, "output");
		EXPECT_FALSE(s) << out;
		EXPECT_NE(s.message().find("is the input"), std::string::npos) << s.message();
		EXPECT_NE(s.message().find(clip.string()), std::string::npos) << s.message();
	}
	EXPECT_TRUE(checkOutputIsNotInput(clip, dir / "b.mp4", "output"));
	EXPECT_TRUE(checkOutputIsNotInput("test-pattern", "test-pattern", "output"));

	// A folder of images and frames written into it.
	fs::create_directory(dir / "in");
	for (const char *name : { "000.png", "001.png" })
		std::ofstream(fs::path(dir / "in") / name) << "png";
	const Status into = checkOutputIsNotInput(dir / "in", dir / "in/%03d.png", "output");
	EXPECT_NE(into.message().find("into the input folder"), std::string::npos) << into.message();
	EXPECT_FALSE(checkOutputIsNotInput(dir / "in", dir / "in/", "output"));
	EXPECT_TRUE(checkOutputIsNotInput(dir / "in", dir / "out/", "output"));
	// One image, and frames named like it beside it.
	const Status over = checkOutputIsNotInput(dir / "in/001.png", dir / "in/%03d.png", "output");
	EXPECT_NE(over.message().find("over the input"), std::string::npos) << over.message();
	EXPECT_TRUE(checkOutputIsNotInput(dir / "in/001.png", dir / "in/frame_%06d.png", "output"));
	// The trace over the input is refused the same way.
	EXPECT_NE(checkOutputIsNotInput(clip, clip, "trace").message().find("trace"), std::string::npos);
}

namespace {

// A small image file whose header is rewritten to declare width × height.
std::string bomb(const TempDir &dir, const std::string &name, int width, int height)
{
	const std::string path = dir / name;
	EXPECT_TRUE(cv::imwrite(path, cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))));
	std::string bytes = bytesOf(path);
	const auto be32 = [&](std::size_t at, std::uint32_t v) {
		for (int i = 0; i < 4; ++i)
			bytes[at + i] = static_cast<char>(v >> (24 - 8 * i));
	};
	const auto le32 = [&](std::size_t at, std::uint32_t v) {
		for (int i = 0; i < 4; ++i)
			bytes[at + i] = static_cast<char>(v >> (8 * i));
	};
	if (name.ends_with(".png")) {
		be32(16, static_cast<std::uint32_t>(width));
		be32(20, static_cast<std::uint32_t>(height));
	} else if (name.ends_with(".bmp")) {
		le32(18, static_cast<std::uint32_t>(width));
		le32(22, static_cast<std::uint32_t>(height));
	} else if (name.ends_with(".jpg")) {
		const std::size_t sof = bytes.find("\xFF\xC0");
		EXPECT_NE(sof, std::string::npos);
		bytes[sof + 5] = static_cast<char>(height >> 8), bytes[sof + 6] = static_cast<char>(height);
		bytes[sof + 7] = static_cast<char>(width >> 8), bytes[sof + 8] = static_cast<char>(width);
	}
	std::ofstream(path, std::ios::binary) << bytes;
	return path;
}

} // namespace

TEST(ImageHeader, GivesTheSizeOfEveryFormatItReads)
{
	TempDir dir;
	for (const char *ext : { ".png", ".jpg", ".bmp", ".ppm", ".pgm", ".webp" }) {
		const std::string path = dir / (std::string("a") + ext);
		const cv::Mat image(37, 53, std::string(ext) == ".pgm" ? CV_8UC1 : CV_8UC3, cv::Scalar::all(90));
		ASSERT_TRUE(cv::imwrite(path, image)) << ext;
		int w = 0, h = 0;
		ASSERT_TRUE(imageSizeFromHeader(path.c_str(), w, h)) << ext;
		EXPECT_EQ(w, 53) << ext;
		EXPECT_EQ(h, 37) << ext;
	}
	std::ofstream(dir / "text.png") << "not an image";
	int w = 0, h = 0;
	EXPECT_FALSE(imageSizeFromHeader((dir / "text.png").c_str(), w, h));
	EXPECT_FALSE(imageSizeFromHeader((dir / "missing.png").c_str(), w, h));
}

TEST(ImageHeader, AnImageDeclaringMoreThanThePipelineTakesIsRefusedBeforeDecoding)
{
	TempDir dir;
	for (const char *name : { "bomb.png", "bomb.bmp", "bomb.jpg" }) {
		const std::string path = bomb(dir, name, 30000, 30000);
		auto still = makeStillImageSource(path, {});
		const Status s = still->open();
		EXPECT_NE(s.message().find("30000x30000, larger than 4096x4096"), std::string::npos) << name << ": " << s.message();
	}
	// In a folder: the first image at open, a later one when it is read.
	fs::create_directory(dir / "folder");
	ASSERT_TRUE(cv::imwrite(dir / "folder/000.png", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))));
	fs::rename(bomb(dir, "bomb2.png", 16, 30000), dir / "folder/001.png");
	auto folder = makeImageFolderSource(dir / "folder", {});
	ASSERT_TRUE(folder->open());
	OwnedImage frame(PixelFormat::Bgr888, 16, 16);
	EXPECT_EQ(folder->read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(folder->read(frame.view()), ReadResult::Error);
	EXPECT_NE(std::string(folder->lastError()).find("16x30000, larger than"), std::string::npos) << folder->lastError();
}
