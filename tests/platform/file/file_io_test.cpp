// File sources and sinks: lossless round trips, frame counts, and clear errors for bad files.
#include "platform/file/file_sinks.hpp"
#include "platform/file/file_sources.hpp"

#include "tests/support/cv_images.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

using namespace moodcam;
using moodcam::test::matOf;
using moodcam::test::noiseImage;
using moodcam::test::TempDir;

namespace {

bool same(const cv::Mat &a, const cv::Mat &b) { return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0; }

// Writes frames 0..count-1 of a 64x48 clip, each drawn by paint(frame, i).
template <typename Paint> void writeClip(const std::string &path, const char *codec, int count, Paint paint)
{
	auto sink = makeVideoFileSink(path, codec);
	ASSERT_TRUE(sink->open({ 64, 48, 25 }).isOk());
	OwnedImage frame(PixelFormat::Bgr888, 64, 48);
	for (int i = 0; i < count; ++i) {
		paint(frame, i);
		ASSERT_TRUE(sink->write(frame.view())) << sink->lastError();
	}
	const Status closed = sink->close();
	ASSERT_TRUE(closed.isOk()) << closed.message();
}

void truncateFile(const std::string &path, double keep)
{
	const auto size = std::filesystem::file_size(path);
	std::filesystem::resize_file(path, static_cast<std::uintmax_t>(static_cast<double>(size) * keep));
}

} // namespace

TEST(FileIo, PngSequenceRoundTripIsBitExact)
{
	TempDir dir;
	std::vector<cv::Mat> images;
	auto sink = makePngSequenceSink(dir / "out/");
	std::filesystem::create_directory(dir / "out");
	ASSERT_TRUE(sink->open({ 48, 32, 30 }).isOk());
	for (unsigned i = 0; i < 4; ++i) {
		images.push_back(noiseImage(48, 32, i));
		ImageView v = packedView(images.back().data, PixelFormat::Bgr888, 48, 32);
		ASSERT_TRUE(sink->write(v)) << sink->lastError();
	}
	ASSERT_TRUE(sink->close().isOk());

	auto source = makeImageFolderSource(dir / "out", {});
	ASSERT_TRUE(source->open().isOk());
	EXPECT_EQ(source->info().frameCount, 4);
	OwnedImage frame(PixelFormat::Bgr888, 48, 32);
	for (int i = 0; i < 4; ++i) {
		ASSERT_EQ(source->read(frame.view()), ReadResult::Frame) << source->lastError();
		EXPECT_TRUE(same(matOf(frame), images[i])) << "frame " << i;
	}
	EXPECT_EQ(source->read(frame.view()), ReadResult::End);
}

TEST(FileIo, VideoFileWritesAndReadsBackEveryFrame)
{
	TempDir dir;
	const std::string path = dir / "clip.avi";
	writeClip(path, "MJPG", 12, [](OwnedImage &f, int i) { matOf(f).setTo(cv::Scalar(i * 20, 100, 200 - i * 10)); });
	OwnedImage frame(PixelFormat::Bgr888, 64, 48);

	auto source = makeVideoFileSource(path, {});
	ASSERT_TRUE(source->open().isOk());
	EXPECT_EQ(source->info().width, 64);
	EXPECT_EQ(source->info().frameCount, 12);
	EXPECT_NEAR(source->info().fps, 25.0, 0.01);
	int n = 0;
	ReadResult r;
	while ((r = source->read(frame.view())) == ReadResult::Frame) {
		// Lossy codec: the flat colour comes back within a few levels.
		EXPECT_NEAR(frame.bytes()[0], n * 20, 6);
		++n;
	}
	EXPECT_EQ(r, ReadResult::End);
	EXPECT_EQ(n, 12);
}

TEST(FileIo, EveryVideoContainerRoundTripsItsFrameCount)
{
	// The sink checks the frame count on close and the source checks it at the end: neither may
	// call a good file of any accepted container short.
	for (const char *ext : { ".mp4", ".avi", ".mkv", ".mov" }) {
		SCOPED_TRACE(ext);
		TempDir dir;
		const std::string path = dir / (std::string("clip") + ext);
		auto sink = makeVideoFileSink(path, "mp4v");
		ASSERT_TRUE(sink->open({ 64, 48, 30 }).isOk());
		OwnedImage frame(PixelFormat::Bgr888, 64, 48);
		for (int i = 0; i < 17; ++i) {
			matOf(frame).setTo(cv::Scalar(i * 10, 50, 90));
			ASSERT_TRUE(sink->write(frame.view()));
		}
		const Status closed = sink->close();
		ASSERT_TRUE(closed.isOk()) << closed.message();
		auto source = makeVideoFileSource(path, {});
		ASSERT_TRUE(source->open().isOk());
		int n = 0;
		ReadResult r;
		while ((r = source->read(frame.view())) == ReadResult::Frame)
			++n;
		EXPECT_EQ(r, ReadResult::End) << source->lastError();
		EXPECT_EQ(n, 17);
	}
}

TEST(FileIo, VideoSourceResizesToTheAskedSizeAndHonoursFrameLimit)
{
	TempDir dir;
	const std::string path = dir / "clip.avi";
	writeClip(path, "MJPG", 6, [](OwnedImage &, int) {});
	FileSourceOptions options;
	options.width = 32;
	options.height = 24;
	options.frames = 4;
	auto source = makeVideoFileSource(path, options);
	ASSERT_TRUE(source->open().isOk());
	EXPECT_EQ(source->info().width, 32);
	EXPECT_EQ(source->info().frameCount, 4);
	OwnedImage small(PixelFormat::Bgr888, 32, 24);
	int n = 0;
	while (source->read(small.view()) == ReadResult::Frame)
		++n;
	EXPECT_EQ(n, 4);
}

TEST(FileIo, StillImageRepeatsNTimes)
{
	TempDir dir;
	const cv::Mat img = noiseImage(20, 10, 3);
	ASSERT_TRUE(cv::imwrite(dir / "a.png", img));
	FileSourceOptions options;
	options.frames = 3;
	auto source = makeStillImageSource(dir / "a.png", options);
	ASSERT_TRUE(source->open().isOk());
	OwnedImage frame(PixelFormat::Bgr888, 20, 10);
	for (int i = 0; i < 3; ++i) {
		ASSERT_EQ(source->read(frame.view()), ReadResult::Frame);
		EXPECT_TRUE(same(matOf(frame), img));
	}
	EXPECT_EQ(source->read(frame.view()), ReadResult::End);
}

TEST(FileIo, GreyAndAlphaImagesBecomeBgr)
{
	TempDir dir;
	cv::Mat grey(8, 8, CV_8UC1, cv::Scalar(77)), rgba(8, 8, CV_8UC4, cv::Scalar(10, 20, 30, 255));
	ASSERT_TRUE(cv::imwrite(dir / "g.png", grey));
	ASSERT_TRUE(cv::imwrite(dir / "a.png", rgba));
	OwnedImage frame(PixelFormat::Bgr888, 8, 8);
	auto g = makeStillImageSource(dir / "g.png", {});
	ASSERT_TRUE(g->open().isOk());
	ASSERT_EQ(g->read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(frame.bytes()[0], 77);
	EXPECT_EQ(frame.bytes()[2], 77);
	auto a = makeStillImageSource(dir / "a.png", {});
	ASSERT_TRUE(a->open().isOk());
	ASSERT_EQ(a->read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(frame.bytes()[0], 10);
	EXPECT_EQ(frame.bytes()[2], 30);
}

TEST(FileIo, MissingEmptyTruncatedAndCorruptInputsSayWhy)
{
	TempDir dir;
	auto expectError = [](CameraSource &s, const std::string &needle) {
		const Status st = s.open();
		ASSERT_FALSE(st.isOk());
		EXPECT_NE(st.message().find(needle), std::string::npos) << st.message();
	};
	expectError(*makeVideoFileSource(dir / "none.mp4", {}), "no such file");
	std::ofstream(dir / "empty.mp4").close();
	expectError(*makeVideoFileSource(dir / "empty.mp4", {}), "file is empty");
	std::ofstream(dir / "junk.mp4") << "this is not a video at all, just some text";
	expectError(*makeVideoFileSource(dir / "junk.mp4", {}), "junk.mp4");

	ASSERT_TRUE(cv::imwrite(dir / "a.png", noiseImage(64, 64, 1)));
	truncateFile(dir / "a.png", 0.3);
	expectError(*makeStillImageSource(dir / "a.png", {}), "cannot decode");
	expectError(*makeImageFolderSource(dir / "nofolder", {}), "no such folder");
	std::filesystem::create_directory(dir / "emptyfolder");
	expectError(*makeImageFolderSource(dir / "emptyfolder", {}), "no images");
}

TEST(FileIo, TruncatedVideoIsAnErrorNotAShortClip)
{
	TempDir dir;
	const std::string path = dir / "clip.avi";
	writeClip(path, "MJPG", 30, [](OwnedImage &f, int) { cv::randu(matOf(f), 0, 255); });
	OwnedImage frame(PixelFormat::Bgr888, 64, 48);
	truncateFile(path, 0.5);
	auto source = makeVideoFileSource(path, {});
	const Status st = source->open();
	if (!st.isOk()) {
		EXPECT_NE(st.message().find("clip.avi"), std::string::npos) << st.message();
		return;
	}
	ReadResult r;
	int n = 0;
	while ((r = source->read(frame.view())) == ReadResult::Frame)
		++n;
	EXPECT_LT(n, 30);
	ASSERT_EQ(r, ReadResult::Error) << "read " << n << " frames of 30 and called it the end";
	EXPECT_NE(std::string(source->lastError()).find("truncated"), std::string::npos) << source->lastError();
}

TEST(FileIo, SixteenBitImagesAreRefusedAtOpen)
{
	TempDir dir;
	cv::Mat deep(8, 8, CV_16UC3, cv::Scalar(1000, 2000, 3000));
	ASSERT_TRUE(cv::imwrite(dir / "deep.png", deep));
	const Status st = makeStillImageSource(dir / "deep.png", {})->open();
	ASSERT_FALSE(st.isOk());
	EXPECT_NE(st.message().find("16-bit samples are not supported"), std::string::npos) << st.message();
}

TEST(FileIo, FolderWithMixedSizesIsAnError)
{
	TempDir dir;
	ASSERT_TRUE(cv::imwrite(dir / "0.png", noiseImage(16, 16, 1)));
	ASSERT_TRUE(cv::imwrite(dir / "1.png", noiseImage(18, 16, 2)));
	auto source = makeImageFolderSource(dir.path(), {});
	ASSERT_TRUE(source->open().isOk());
	OwnedImage frame(PixelFormat::Bgr888, 16, 16);
	EXPECT_EQ(source->read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(source->read(frame.view()), ReadResult::Error);
	EXPECT_NE(std::string(source->lastError()).find("18x16"), std::string::npos) << source->lastError();
}

TEST(FileIo, UnwritableOutputsSayWhy)
{
	TempDir dir;
	std::ofstream(dir / "file").close();
	const Status a = makeVideoFileSink(dir / "missing/out.mp4", "mp4v")->open({ 32, 32, 30 });
	EXPECT_NE(a.message().find("does not exist"), std::string::npos) << a.message();
	const Status b = makeVideoFileSink(dir / "file/out.mp4", "mp4v")->open({ 32, 32, 30 });
	EXPECT_NE(b.message().find("is not a folder"), std::string::npos) << b.message();
	const Status c = makePngSequenceSink(dir / "x.png")->open({ 32, 32, 30 });
	EXPECT_NE(c.message().find("%06d"), std::string::npos) << c.message();
	const Status d = makeVideoFileSink(dir / "out.mp4", "toolong")->open({ 32, 32, 30 });
	EXPECT_NE(d.message().find("four characters"), std::string::npos) << d.message();
}

// A 2:1 picture into a square frame: red | grey | grey | blue in quarters across.
TEST(FileIo, AFrameOfAnotherShapeIsCroppedLetterboxedOrStretched)
{
	TempDir dir;
	cv::Mat wide(200, 400, CV_8UC3, cv::Scalar(128, 128, 128));
	wide(cv::Rect(0, 0, 100, 200)).setTo(cv::Scalar(0, 0, 255));
	wide(cv::Rect(300, 0, 100, 200)).setTo(cv::Scalar(255, 0, 0));
	const std::string path = dir / "wide.png";
	ASSERT_TRUE(cv::imwrite(path, wide));
	const auto frameWith = [&](FrameFit fit) {
		FileSourceOptions o;
		o.width = o.height = 200;
		o.fit = fit;
		auto source = makeStillImageSource(path, o);
		EXPECT_TRUE(source->open());
		OwnedImage frame(PixelFormat::Bgr888, 200, 200);
		EXPECT_EQ(source->read(frame.view()), ReadResult::Frame) << source->lastError();
		return matOf(frame).clone();
	};
	const auto at = [](const cv::Mat &m, int x, int y) { return m.at<cv::Vec3b>(y, x); };
	const cv::Vec3b grey(128, 128, 128), red(0, 0, 255), blue(255, 0, 0), black(0, 0, 0);

	const cv::Mat crop = frameWith(FrameFit::Crop); // the middle half, filling the frame
	for (int x : { 2, 100, 197 })
		for (int y : { 2, 100, 197 })
			EXPECT_EQ(at(crop, x, y), grey) << "crop at " << x << "," << y;
	const cv::Mat box = frameWith(FrameFit::Letterbox); // all of it, 200x100, bars above and below
	EXPECT_EQ(at(box, 100, 20), black);
	EXPECT_EQ(at(box, 100, 180), black);
	EXPECT_EQ(at(box, 20, 100), red);
	EXPECT_EQ(at(box, 100, 100), grey);
	EXPECT_EQ(at(box, 180, 100), blue);
	const cv::Mat stretched = frameWith(FrameFit::Stretch); // all of it, squeezed across
	EXPECT_EQ(at(stretched, 20, 20), red);
	EXPECT_EQ(at(stretched, 180, 180), blue);
	EXPECT_EQ(at(stretched, 100, 100), grey);
}
