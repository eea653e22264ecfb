// A camera of another size than the pipeline's, brought to it as input.fit says.
#include "firmware/fitted_source.hpp"
#include "platform/file/cv_view.hpp"

#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <string>

using namespace moodcam;

namespace {

// A 4:3 camera whose every frame is grey with a white disc in the middle.
class DiscCamera final : public CameraSource
{
public:
	DiscCamera(int width, int height) : frame_(PixelFormat::Bgr888, width, height)
	{
		cv::Mat m = bgrMatOf(frame_.view());
		m.setTo(cv::Scalar::all(90));
		cv::circle(m, { width / 2, height / 2 }, height / 4, cv::Scalar::all(255), cv::FILLED);
	}
	ReadResult next = ReadResult::Frame;
	int reads = 0;
	int lastWidth = 0;

	Status open() override
	{
		info_ = { frame_.view().width, frame_.view().height, 30.0, true, -1, "disc camera" };
		return Status::ok();
	}
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override
	{
		++reads;
		lastWidth = dst.width;
		if (next != ReadResult::Frame)
			return next;
		return convertImage(frame_.view(), dst) ? ReadResult::Frame : ReadResult::Error;
	}
	const char *lastError() const noexcept override { return "disc camera failed"; }

private:
	OwnedImage frame_;
	SourceInfo info_;
};

// A disc camera (640x480 unless told) fitted to 1280x720 and opened; inner scripts the camera.
struct Fitted {
	explicit Fitted(FrameFit fit, int cameraWidth = 640, int cameraHeight = 480)
	{
		auto camera = std::make_unique<DiscCamera>(cameraWidth, cameraHeight);
		inner = camera.get();
		source = std::make_unique<FittedSource>(std::move(camera), 1280, 720, fit);
		const Status st = source->open();
		EXPECT_TRUE(st.isOk()) << st.message();
	}
	DiscCamera *inner = nullptr;
	std::unique_ptr<FittedSource> source;
};

// The white disc's bounding box in a BGR frame.
cv::Rect discBox(const cv::Mat &bgr)
{
	cv::Mat grey, white;
	cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
	cv::threshold(grey, white, 200, 255, cv::THRESH_BINARY);
	return cv::boundingRect(white);
}

cv::Mat fitted(FrameFit fit)
{
	Fitted f(fit);
	EXPECT_TRUE(f.source->fitting());
	OwnedImage frame(PixelFormat::Bgr888, 1280, 720);
	EXPECT_EQ(f.source->read(frame.view()), ReadResult::Frame) << f.source->lastError();
	return bgrMatOf(frame.view()).clone();
}

} // namespace

TEST(FittedSource, ACameraOfTheAskedSizePassesStraightThrough)
{
	Fitted f(FrameFit::Crop, 1280, 720);
	EXPECT_FALSE(f.source->fitting());
	EXPECT_EQ(f.source->info().description, "disc camera");
	OwnedImage frame(PixelFormat::Bgr888, 1280, 720);
	ASSERT_EQ(f.source->read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(f.inner->lastWidth, 1280); // read into the loop's frame itself
}

TEST(FittedSource, A4By3CameraIsCroppedToFillA16By9FrameAndKeepsItsProportions)
{
	const cv::Mat out = fitted(FrameFit::Crop);
	const cv::Rect disc = discBox(out);
	// 640x480 cropped to 640x360, scaled by 2: the disc (diameter 240) is 480 across and high.
	EXPECT_NEAR(disc.width, 482, 4);
	EXPECT_NEAR(disc.height, disc.width, 2);
	EXPECT_NEAR(disc.x + disc.width / 2, 640, 2);
	EXPECT_NEAR(disc.y + disc.height / 2, 360, 2);
	EXPECT_EQ(out.at<cv::Vec3b>(0, 0)[0], 90); // no bars: the frame is filled
	EXPECT_EQ(out.at<cv::Vec3b>(719, 1279)[0], 90);
}

TEST(FittedSource, LetterboxKeepsAllOfTheFrameBetweenBlackBars)
{
	const cv::Mat out = fitted(FrameFit::Letterbox);
	const cv::Rect disc = discBox(out);
	// 640x480 scaled by 1.5 to 960x720, centred: 160 columns of black each side.
	EXPECT_NEAR(disc.width, 362, 4);
	EXPECT_NEAR(disc.height, disc.width, 2);
	EXPECT_EQ(out.at<cv::Vec3b>(360, 100)[0], 0);
	EXPECT_EQ(out.at<cv::Vec3b>(360, 1180)[0], 0);
	EXPECT_EQ(out.at<cv::Vec3b>(360, 170)[0], 90);
}

TEST(FittedSource, StretchDistortsAsAsked)
{
	const cv::Rect disc = discBox(fitted(FrameFit::Stretch));
	EXPECT_NEAR(disc.width, 482, 4); // x2 across
	EXPECT_NEAR(disc.height, 362, 4); // x1.5 down
}

TEST(FittedSource, SaysWhatTheCameraGivesAndHowItIsFitted)
{
	Fitted f(FrameFit::Crop);
	EXPECT_EQ(f.source->info().width, 1280);
	EXPECT_EQ(f.source->info().height, 720);
	EXPECT_EQ(f.source->info().description, "disc camera, cropped to 1280x720");
}

TEST(FittedSource, FitsIntoAnyPixelFormat)
{
	Fitted f(FrameFit::Crop);
	OwnedImage nv12(PixelFormat::Nv12, 1280, 720);
	ASSERT_EQ(f.source->read(nv12.view()), ReadResult::Frame) << f.source->lastError();
	const ImageView &v = nv12.view();
	EXPECT_GT(v.row(0, 360)[640], 200); // the disc's luma in the middle
	EXPECT_LT(v.row(0, 10)[10], 120);
}

TEST(FittedSource, PassesTimeoutsAndErrorsThroughWithTheCamerasWords)
{
	Fitted f(FrameFit::Crop);
	OwnedImage frame(PixelFormat::Bgr888, 1280, 720);
	f.inner->next = ReadResult::Timeout;
	EXPECT_EQ(f.source->read(frame.view()), ReadResult::Timeout);
	f.inner->next = ReadResult::Error;
	EXPECT_EQ(f.source->read(frame.view()), ReadResult::Error);
	EXPECT_STREQ(f.source->lastError(), "disc camera failed");
	EXPECT_EQ(f.inner->lastWidth, 640); // read at the camera's own size
}

TEST(FittedSource, RefusesAFrameOfAnotherSizeWithoutTakingOneFromTheCamera)
{
	Fitted f(FrameFit::Crop);
	OwnedImage small(PixelFormat::Bgr888, 320, 240);
	EXPECT_EQ(f.source->read(small.view()), ReadResult::Error);
	EXPECT_EQ(std::string(f.source->lastError()), "camera: frame buffer is 320x240, frames are 1280x720");
	EXPECT_EQ(f.inner->reads, 0);
}
