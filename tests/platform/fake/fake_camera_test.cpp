// Fake camera: stamped pattern frames, a steady cadence on the clock, scripted faults.
#include "platform/fake/fake_camera.hpp"

#include "core/base/color_convert.hpp"
#include "core/base/owned_image.hpp"
#include "platform/fake/manual_clock.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace moodcam;

TEST(FakeCamera, StampsFrameNumbersAndEnds)
{
	FakeCameraScript script;
	script.width = 64;
	script.height = 32;
	script.live = false;
	script.frames = 3;
	FakeCamera cam(script, nullptr);
	ASSERT_TRUE(cam.open().isOk());
	OwnedImage frame(PixelFormat::Bgr888, 64, 32);
	for (std::uint64_t n = 0; n < 3; ++n) {
		ASSERT_EQ(cam.read(frame.view()), ReadResult::Frame);
		EXPECT_EQ(FakeCamera::stampOf(frame.view()), n);
	}
	EXPECT_EQ(cam.read(frame.view()), ReadResult::End);
}

TEST(FakeCamera, LiveCameraPacesOnTheClock)
{
	ManualClock clock(1'000);
	FakeCameraScript script;
	script.width = 32;
	script.height = 16;
	script.fps = 50;
	FakeCamera cam(script, &clock);
	ASSERT_TRUE(cam.open().isOk());
	OwnedImage frame(PixelFormat::Bgr888, 32, 16);
	for (int i = 0; i < 5; ++i)
		ASSERT_EQ(cam.read(frame.view()), ReadResult::Frame);
	// Five frames at 50 fps: the fifth is due 4 intervals after the first.
	EXPECT_EQ(clock.nowNs(), 1'000 + 4 * 20'000'000);
}

TEST(FakeCamera, ScriptedFaultsAndUnplugged)
{
	FakeCameraScript script;
	script.width = 32;
	script.height = 16;
	script.live = false;
	script.faults = { { 1, ReadResult::Timeout }, { 2, ReadResult::Error } };
	FakeCamera cam(script, nullptr);
	ASSERT_TRUE(cam.open().isOk());
	OwnedImage frame(PixelFormat::Bgr888, 32, 16);
	EXPECT_EQ(cam.read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(cam.read(frame.view()), ReadResult::Timeout);
	EXPECT_EQ(cam.read(frame.view()), ReadResult::Error);
	EXPECT_NE(std::string(cam.lastError()).find("scripted error"), std::string::npos);
	EXPECT_EQ(cam.read(frame.view()), ReadResult::Frame);
	EXPECT_EQ(FakeCamera::stampOf(frame.view()), 1u);

	script.failOpen = true;
	FakeCamera unplugged(script, nullptr);
	const Status s = unplugged.open();
	EXPECT_EQ(s.code(), StatusCode::Unavailable);
}

TEST(FakeCamera, ConvertsIntoOtherFormats)
{
	FakeCameraScript script;
	script.width = 32;
	script.height = 16;
	script.live = false;
	FakeCamera cam(script, nullptr);
	ASSERT_TRUE(cam.open().isOk());
	OwnedImage nv12(PixelFormat::Nv12, 32, 16), wrong(PixelFormat::Bgr888, 30, 16);
	EXPECT_EQ(cam.read(nv12.view()), ReadResult::Frame);
	EXPECT_EQ(cam.read(wrong.view()), ReadResult::Error);
	EXPECT_NE(std::string(cam.lastError()).find("30x16"), std::string::npos);
}
