// libcamera source: without a camera, a named error; with one, frames of the asked size.
#include "core/base/owned_image.hpp"
#include "platform/libcamera/libcamera_source.hpp"

#include <libcamera/libcamera.h>

#include <gtest/gtest.h>

namespace moodcam {
namespace {

std::size_t cameraCount()
{
	libcamera::CameraManager cm;
	if (cm.start() < 0)
		return 0;
	const std::size_t n = cm.cameras().size();
	cm.stop();
	return n;
}

TEST(LibcameraSource, NoCameraIsANamedError)
{
	if (cameraCount() > 0)
		GTEST_SKIP() << "a camera is attached; this checks the no-camera message";
	LibcameraSource s({});
	const Status st = s.open();
	ASSERT_FALSE(st);
	EXPECT_EQ(st.code(), StatusCode::NotFound);
	EXPECT_EQ(st.message(), "libcamera: no camera found (0 cameras)");
}

TEST(LibcameraSource, CapturesFramesFromARealCamera)
{
	if (cameraCount() == 0)
		GTEST_SKIP() << "no libcamera camera on this machine";
	LibcameraSource s({ "", 640, 480, 30.0, 4, 1000 });
	ASSERT_TRUE(s.open()) << s.lastError();
	EXPECT_EQ(s.info().width, 640);
	OwnedImage frame(PixelFormat::Bgr888, 640, 480);
	int frames = 0;
	for (int i = 0; i < 30; ++i)
		frames += s.read(frame.view()) == ReadResult::Frame;
	EXPECT_GE(frames, 25);
	OwnedImage wrong(PixelFormat::Bgr888, 320, 240);
	EXPECT_EQ(s.read(wrong.view()), ReadResult::Error);
}

} // namespace
} // namespace moodcam
