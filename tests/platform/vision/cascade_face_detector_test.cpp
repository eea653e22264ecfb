// The LBP detector: refuses bad cascade files by name, finds the astronaut in every pixel format,
// honours a search region, survives degenerate frames.
#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"
#include "platform/vision/cascade_face_detector.hpp"
#include "tests/support/face_photos.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <fstream>

namespace moodcam {
namespace {

TEST(CascadeFaceDetector, RefusesMissingAndBogusFiles)
{
	auto missing = CascadeFaceDetector::open("/nonexistent/cascade.xml");
	ASSERT_FALSE(missing);
	EXPECT_NE(missing.status().message().find("'/nonexistent/cascade.xml'"), std::string::npos);
	test::TempDir dir;
	const std::string bogus = dir.path() + "/bogus.xml";
	std::ofstream(bogus) << "<?xml version=\"1.0\"?><opencv_storage><nothing/></opencv_storage>\n";
	auto b = CascadeFaceDetector::open(bogus);
	ASSERT_FALSE(b);
	EXPECT_NE(b.status().message().find("not an OpenCV cascade"), std::string::npos) << b.status().message();
	const std::string garbage = dir.path() + "/garbage.xml";
	std::ofstream(garbage) << "\x01\x02 not xml at all";
	EXPECT_FALSE(CascadeFaceDetector::open(garbage));
	EXPECT_FALSE(CascadeFaceDetector::open(test::kDetectorPath, CascadeSettings { 0.0f, 0.4f, 1.2, 3 }));
}

TEST(CascadeFaceDetector, RefusesDeepNestingOtherFormatsAndSlowCascades)
{
	test::TempDir dir;
	std::string deep = "<?xml version=\"1.0\"?><opencv_storage>";
	for (int i = 0; i < 20000; ++i)
		deep += "<a>";
	for (int i = 0; i < 20000; ++i)
		deep += "</a>";
	deep += "</opencv_storage>\n";
	std::ofstream(dir.path() + "/deep.xml") << deep;
	auto d = CascadeFaceDetector::open(dir.path() + "/deep.xml");
	ASSERT_FALSE(d);
	EXPECT_NE(d.status().message().find("nested 20001 levels deep"), std::string::npos) << d.status().message();
	// OpenCV would read these as YAML and JSON, whatever the name says.
	std::ofstream(dir.path() + "/yaml.xml") << "%YAML:1.0\n---\ncascade:\n  stageType: BOOST\n";
	std::ofstream(dir.path() + "/json.xml") << std::string(20000, '[') << std::string(20000, ']');
	for (const char *name : { "/yaml.xml", "/json.xml" }) {
		auto other = CascadeFaceDetector::open(dir.path() + name);
		ASSERT_FALSE(other);
		EXPECT_NE(other.status().message().find("not an XML cascade"), std::string::npos) << other.status().message();
	}
	{
		std::ofstream big(dir.path() + "/big.xml");
		big << "<?xml version=\"1.0\"?>" << std::string(5 << 20, ' ');
	}
	auto big = CascadeFaceDetector::open(dir.path() + "/big.xml");
	ASSERT_FALSE(big);
	EXPECT_NE(big.status().message().find("larger than"), std::string::npos) << big.status().message();
	const char *haar = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
	if (std::filesystem::exists(haar)) {
		auto h = CascadeFaceDetector::open(haar);
		ASSERT_FALSE(h);
		EXPECT_NE(h.status().message().find("not an LBP cascade"), std::string::npos) << h.status().message();
	}
	EXPECT_TRUE(CascadeFaceDetector::open(test::kDetectorPath)) << "the LBP cascade still loads";
}

class CascadeOnAstronaut : public ::testing::Test
{
protected:
	void SetUp() override
	{
		if (const std::string why = test::missingFaceAssets(); !why.empty())
			GTEST_SKIP() << why;
		auto d = CascadeFaceDetector::open(test::kDetectorPath);
		ASSERT_TRUE(d) << d.status().message();
		detector_ = std::move(*d);
		cv::Mat photo = cv::imread(MOODCAM_ASSET_DIR "/astronaut.png", cv::IMREAD_COLOR);
		cv::resize(photo(cv::Rect(60, 0, 400, 300)), frame_, cv::Size(640, 480), 0, 0, cv::INTER_AREA);
	}
	std::unique_ptr<CascadeFaceDetector> detector_;
	cv::Mat frame_;
};

TEST_F(CascadeOnAstronaut, FindsTheFaceInEveryPixelFormat)
{
	const ImageView bgr = test::viewOf(frame_);
	FaceBox ref;
	ASSERT_EQ(detector_->detect(bgr, nullptr, &ref, 1), 1);
	for (PixelFormat f : { PixelFormat::Rgb888, PixelFormat::Yuyv, PixelFormat::Nv12 }) {
		OwnedImage img(f, 640, 480);
		ASSERT_TRUE(convertImage(bgr, img.view()));
		FaceBox box;
		ASSERT_EQ(detector_->detect(img.view(), nullptr, &box, 1), 1) << pixelFormatName(f);
		EXPECT_NEAR(box.x, ref.x, 0.1f * ref.w) << pixelFormatName(f);
		EXPECT_NEAR(box.w, ref.w, 0.15f * ref.w) << pixelFormatName(f);
	}
}

TEST_F(CascadeOnAstronaut, SearchesOnlyTheRegionItIsGiven)
{
	FaceBox face;
	ASSERT_EQ(detector_->detect(test::viewOf(frame_), nullptr, &face, 1), 1);
	const FaceBox around { face.x - face.w * 0.3f, face.y - face.h * 0.3f, face.w * 1.6f, face.h * 1.6f };
	FaceBox found;
	EXPECT_EQ(detector_->detect(test::viewOf(frame_), &around, &found, 1), 1);
	EXPECT_NEAR(found.x, face.x, 0.15f * face.w);
	const FaceBox elsewhere { 0, 0, face.x - 2, 480 }; // left of the face
	EXPECT_EQ(detector_->detect(test::viewOf(frame_), &elsewhere, &found, 1), 0);
	const FaceBox outside { 5000, 5000, 100, 100 };
	EXPECT_EQ(detector_->detect(test::viewOf(frame_), &outside, &found, 1), 0);
}

TEST_F(CascadeOnAstronaut, DegenerateFramesFindNothing)
{
	FaceBox box;
	EXPECT_EQ(detector_->detect(ImageView {}, nullptr, &box, 1), 0);
	std::uint8_t px[3] = {};
	EXPECT_EQ(detector_->detect(packedView(px, PixelFormat::Bgr888, 1, 1), nullptr, &box, 1), 0);
	const cv::Mat flat(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
	EXPECT_EQ(detector_->detect(test::viewOf(flat), nullptr, &box, 1), 0);
	EXPECT_EQ(detector_->detect(test::viewOf(frame_), nullptr, &box, 0), 0);
}

} // namespace
} // namespace moodcam
