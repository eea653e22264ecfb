// The device back ends on real hardware: each test runs when its device is there (a webcam at
// /dev/video0, the moodcam loopback at /dev/video10, a DRM card with a display) and skips with
// the reason otherwise. On the box these are the end-to-end checks of the adapters.
#include "core/base/owned_image.hpp"
#include "platform/v4l2/v4l2_camera_source.hpp"
#include "platform/v4l2/v4l2_output_sink.hpp"
#if MOODCAM_HAVE_DRM
#include "platform/drm/drm_sink.hpp"
#endif

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

namespace moodcam {
namespace {

bool exists(const char *path)
{
	std::error_code ec;
	return std::filesystem::exists(path, ec);
}

TEST(RealDevices, WebcamDeliversFrames)
{
	if (!exists("/dev/video0"))
		GTEST_SKIP() << "no /dev/video0 on this machine";
	V4l2CameraSource camera("/dev/video0", 640, 480, 30.0);
	const Status opened = camera.open();
	if (!opened)
		GTEST_SKIP() << "/dev/video0 is not a usable 640x480 webcam here: " << opened.message();
	OwnedImage frame(PixelFormat::Bgr888, 640, 480);
	int frames = 0;
	for (int i = 0; i < 30; ++i)
		frames += camera.read(frame.view()) == ReadResult::Frame;
	EXPECT_GE(frames, 20) << camera.lastError();
}

TEST(RealDevices, LoopbackTakesFrames)
{
	if (!exists("/dev/video10"))
		GTEST_SKIP() << "no /dev/video10 (v4l2loopback with video_nr=10 is not loaded)";
	V4l2OutputSink sink("/dev/video10", PixelFormat::Yuyv);
	ASSERT_TRUE(sink.open({ 640, 480, 30.0 }));
	OwnedImage frame(PixelFormat::Bgr888, 640, 480);
	std::memset(frame.view().planes[0], 128, frame.view().strides[0] * 480);
	for (int i = 0; i < 30; ++i)
		ASSERT_TRUE(sink.write(frame.view())) << sink.lastError();
	EXPECT_TRUE(sink.close());
}

TEST(RealDevices, HdmiShowsFrames)
{
#if MOODCAM_HAVE_DRM
	if (!exists("/dev/dri/card0"))
		GTEST_SKIP() << "no /dev/dri/card0 on this machine";
	DrmSink sink;
	const Status opened = sink.open({ 640, 480, 30.0 });
	if (!opened)
		GTEST_SKIP() << "no usable display: " << opened.message();
	OwnedImage frame(PixelFormat::Bgr888, 640, 480);
	int shown = 0;
	for (int i = 0; i < 30; ++i)
		shown += sink.write(frame.view());
	EXPECT_GE(shown, 20) << sink.lastError();
	EXPECT_TRUE(sink.close());
#else
	GTEST_SKIP() << "built without DRM (MOODCAM_WITH_DRM)";
#endif
}

} // namespace
} // namespace moodcam
