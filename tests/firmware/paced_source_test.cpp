// PacedSource: frames on a fixed schedule, a schedule restart when reading falls behind, quick interrupt.
#include "firmware/paced_source.hpp"

#include "core/base/owned_image.hpp"

#include "platform/fake/fake_camera.hpp"
#include "platform/fake/manual_clock.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace moodcam;

namespace {

std::unique_ptr<CameraSource> fileLikeCamera()
{
	FakeCameraScript script;
	script.width = 32;
	script.height = 16;
	script.live = false;
	return std::make_unique<FakeCamera>(script, nullptr);
}

} // namespace

TEST(PacedSource, DeliversOnAFixedScheduleStartingAtTheFirstRead)
{
	ManualClock clock(5'000'000);
	PacedSource paced(fileLikeCamera(), 25.0, clock);
	ASSERT_TRUE(paced.open().isOk());
	EXPECT_TRUE(paced.info().live);
	clock.advanceNs(300'000'000); // opening the sink took a while: no burst of "late" frames
	OwnedImage f(PixelFormat::Bgr888, 32, 16);
	for (int i = 0; i < 4; ++i) {
		ASSERT_EQ(paced.read(f.view()), ReadResult::Frame);
		EXPECT_EQ(paced.lastTimestampNs(), 305'000'000 + i * 40'000'000);
	}
	EXPECT_EQ(paced.scheduleRestarts(), 0);
}

TEST(PacedSource, RestartsTheScheduleWhenReadingFallsBehind)
{
	ManualClock clock(0);
	PacedSource paced(fileLikeCamera(), 25.0, clock);
	ASSERT_TRUE(paced.open().isOk());
	OwnedImage f(PixelFormat::Bgr888, 32, 16);
	ASSERT_EQ(paced.read(f.view()), ReadResult::Frame);
	clock.advanceNs(500'000'000); // a stall of 12 frame times
	ASSERT_EQ(paced.read(f.view()), ReadResult::Frame);
	EXPECT_EQ(paced.lastTimestampNs(), 500'000'000) << "the late frame is stamped now, not 12 frames ago";
	EXPECT_EQ(paced.scheduleRestarts(), 1);
}

TEST(PacedSource, InterruptEndsAWait)
{
	ManualClock clock(0);
	PacedSource paced(fileLikeCamera(), 1.0, clock);
	ASSERT_TRUE(paced.open().isOk());
	OwnedImage f(PixelFormat::Bgr888, 32, 16);
	ASSERT_EQ(paced.read(f.view()), ReadResult::Frame);
	const std::int64_t before = clock.nowNs();
	paced.interrupt();
	EXPECT_EQ(paced.read(f.view()), ReadResult::End);
	EXPECT_EQ(clock.nowNs(), before) << "the wait for the next frame (1 s away) must end at once";
}
