// A camera that times out, unplugs, is missing at start and comes back: the output keeps its frame
// rate (last good frame, then the card), the loss and the return are logged, reopens back off.
#include "firmware/resilient_source.hpp"
#include "platform/fake/manual_clock.hpp"
#include "platform/fake/recording_notifier.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace moodcam {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// Shared by every camera the maker builds: what "the device" does right now.
struct World {
	ManualClock clock;
	bool plugged = true;
	bool failsAtOnce = false; // unplugged, every call fails at once (a real driver's ENODEV), not after a frame time
	int opens = 0;
	int frames = 0; // delivered so far, stamped into pixel 0
};

class WorldCamera final : public CameraSource
{
public:
	explicit WorldCamera(World &w) : w_(w) {}
	Status open() override
	{
		++w_.opens;
		if (!w_.plugged)
			return notFound("camera '/dev/video0': No such file or directory");
		info_ = { 64, 48, 30.0, true, -1, "world camera" };
		return {};
	}
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override
	{
		if (!w_.plugged && w_.failsAtOnce) {
			error_ = "camera '/dev/video0' was unplugged (VIDIOC_DQBUF: No such device)";
			return ReadResult::Error;
		}
		w_.clock.sleepUntilNs(w_.clock.nowNs() + 33 * kMs); // a sensor's frame time
		if (!w_.plugged) {
			error_ = "camera '/dev/video0' was unplugged";
			return ReadResult::Error;
		}
		std::memset(dst.planes[0], 0, dst.strides[0] * dst.height);
		dst.planes[0][0] = static_cast<std::uint8_t>(++w_.frames);
		return ReadResult::Frame;
	}
	const char *lastError() const noexcept override { return error_; }

private:
	World &w_;
	SourceInfo info_;
	const char *error_ = "";
};

void paintCard(const ImageView &bgr) { std::memset(bgr.planes[0], 200, bgr.strides[0] * bgr.height); }

struct Rig {
	World world;
	RecordingHealthLog log;
	std::atomic<bool> lost { false };
	ResilientSettings settings { {}, 64, 48, 30.0 };
	ResilientSource source { [this] { return std::make_unique<WorldCamera>(world); }, settings, world.clock, paintCard, &log, &lost };
	OwnedImage frame { PixelFormat::Bgr888, 64, 48 };

	ReadResult read() { return source.read(frame.view()); }
	int stamp() const { return frame.view().planes[0][0]; }
	bool isCard() const { return frame.view().planes[0][0] == 200 && frame.view().planes[0][100] == 200; }
};

TEST(ResilientSource, UnplugHoldsTheLastFrameThenTheCardAtTheFrameRate)
{
	Rig r;
	ASSERT_TRUE(r.source.open());
	for (int i = 0; i < 10; ++i)
		ASSERT_EQ(r.read(), ReadResult::Frame);
	EXPECT_EQ(r.stamp(), 10);
	r.world.plugged = false;
	// Hiccups first: errors go to the loop until the stall limit (500 ms).
	int errors = 0;
	while (r.read() == ReadResult::Error)
		++errors;
	EXPECT_GE(errors, 13);
	EXPECT_LE(errors, 16);
	EXPECT_TRUE(r.lost.load());
	ASSERT_FALSE(r.log.events().empty());
	EXPECT_EQ(r.log.events().back().first, ServiceEvent::CameraLost);
	EXPECT_EQ(r.log.events().back().second, "camera '/dev/video0' was unplugged");
	EXPECT_EQ(r.stamp(), 10); // the hold frame
	// Frames keep coming at 30 FPS: hold the last good one for 1 s, then the card.
	const std::int64_t t0 = r.world.clock.nowNs();
	int held = 0, cards = 0;
	for (int i = 0; i < 90; ++i) {
		ASSERT_EQ(r.read(), ReadResult::Frame);
		(r.isCard() ? cards : held) += 1;
		if (!r.isCard()) {
			EXPECT_EQ(r.stamp(), 10);
		}
	}
	const double seconds = static_cast<double>(r.world.clock.nowNs() - t0) * 1e-9;
	EXPECT_NEAR(90 / seconds, 30.0, 1.5);
	EXPECT_NEAR(held, 30, 3);
	EXPECT_NEAR(cards, 60, 3);
	// Reopen attempts back off: 250 ms, then 500, 1000 (3 s of loss: 3 or 4 attempts).
	EXPECT_GE(r.source.reopenAttempts(), 3);
	EXPECT_LE(r.source.reopenAttempts(), 4);
}

TEST(ResilientSource, ADeviceGoneThatFailsAtOnceStillTakesTheStallToBeLost)
{
	// vivid unbound under a reading firmware: every DQBUF fails at once with ENODEV. The loop would
	// take 100 such errors in a row as fatal; at the camera's pace the stall is reached first.
	Rig r;
	ASSERT_TRUE(r.source.open());
	ASSERT_EQ(r.read(), ReadResult::Frame);
	r.world.plugged = false;
	r.world.failsAtOnce = true;
	const std::int64_t t0 = r.world.clock.nowNs();
	int errors = 0;
	while (errors < 200 && r.read() == ReadResult::Error) // bounded: unpaced, no time would pass
		++errors;
	const double ms = static_cast<double>(r.world.clock.nowNs() - t0) * 1e-6;
	EXPECT_GE(errors, 13);
	EXPECT_LE(errors, 17) << "far below the loop's 100";
	EXPECT_GE(ms, 450.0);
	EXPECT_LE(ms, 600.0);
	EXPECT_TRUE(r.lost.load());
	EXPECT_EQ(r.log.events().back().first, ServiceEvent::CameraLost);
}

TEST(ResilientSource, ReplugBringsTheCameraBack)
{
	Rig r;
	ASSERT_TRUE(r.source.open());
	ASSERT_EQ(r.read(), ReadResult::Frame);
	r.world.plugged = false;
	while (r.read() != ReadResult::Frame) {
	}
	for (int i = 0; i < 30; ++i)
		r.read();
	r.world.plugged = true;
	bool back = false;
	for (int i = 0; i < 120 && !back; ++i) {
		ASSERT_EQ(r.read(), ReadResult::Frame);
		back = !r.lost.load();
	}
	ASSERT_TRUE(back);
	EXPECT_EQ(r.log.events().back().first, ServiceEvent::CameraBack);
	const int before = r.world.frames;
	ASSERT_EQ(r.read(), ReadResult::Frame);
	EXPECT_EQ(r.stamp(), (before + 1) & 0xff); // live frames again
	EXPECT_EQ(r.source.state(), CameraState::Streaming);
}

TEST(ResilientSource, MissingAtStartRunsTheCardAndKeepsTrying)
{
	Rig r;
	r.world.plugged = false;
	ASSERT_TRUE(r.source.open());
	EXPECT_EQ(r.source.info().width, 64);
	EXPECT_TRUE(r.source.info().live);
	EXPECT_TRUE(r.lost.load());
	ASSERT_EQ(r.read(), ReadResult::Frame);
	EXPECT_TRUE(r.isCard());
	for (int i = 0; i < 60; ++i)
		r.read();
	EXPECT_GE(r.world.opens, 3);
	r.world.plugged = true;
	for (int i = 0; i < 60 && r.lost.load(); ++i)
		r.read();
	EXPECT_FALSE(r.lost.load());
}

TEST(ResilientSource, MissingAtStartWithoutASizeIsAnError)
{
	World w;
	w.plugged = false;
	ResilientSource s([&w] { return std::make_unique<WorldCamera>(w); }, ResilientSettings {}, w.clock, paintCard, nullptr, nullptr);
	const Status st = s.open();
	ASSERT_FALSE(st);
	EXPECT_EQ(st.message(), "camera '/dev/video0': No such file or directory");
}

TEST(ResilientSource, WrongFrameBufferIsAnError)
{
	Rig r;
	ASSERT_TRUE(r.source.open());
	OwnedImage small(PixelFormat::Bgr888, 32, 24);
	EXPECT_EQ(r.source.read(small.view()), ReadResult::Error);
	EXPECT_STREQ(r.source.lastError(), "camera: frame buffer is 32x24, the camera gives 64x48");
}

} // namespace
} // namespace moodcam
