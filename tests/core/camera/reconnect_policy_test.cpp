// The camera-loss state machine: hiccups are not losses, a loss holds the last frame then shows
// the card, reopen attempts back off from 250 ms to 5 s, a frame ends the loss.
#include "core/camera/reconnect_policy.hpp"

#include <gtest/gtest.h>

namespace moodcam {
namespace {

constexpr std::int64_t kMs = 1'000'000;

ReconnectPolicy configured()
{
	ReconnectPolicy p;
	EXPECT_TRUE(p.configure({}));
	return p;
}

TEST(ReconnectPolicy, ShortFailuresAreNotALoss)
{
	ReconnectPolicy p = configured();
	p.onFrame(0);
	EXPECT_FALSE(p.onFailure(100 * kMs));
	EXPECT_FALSE(p.onFailure(499 * kMs));
	p.onFrame(520 * kMs);
	EXPECT_FALSE(p.onFailure(900 * kMs)); // measured from the last frame, not the first failure
	EXPECT_EQ(p.state(), CameraState::Streaming);
	EXPECT_EQ(p.losses(), 0);
}

TEST(ReconnectPolicy, LossHoldsTheLastFrameThenShowsTheCard)
{
	ReconnectPolicy p = configured();
	p.onFrame(0);
	EXPECT_FALSE(p.onFailure(300 * kMs));
	EXPECT_TRUE(p.onFailure(500 * kMs));
	EXPECT_FALSE(p.onFailure(600 * kMs)); // reported once
	EXPECT_EQ(p.state(), CameraState::Lost);
	EXPECT_EQ(p.lostFrame(900 * kMs), LostFrame::LastGood);
	EXPECT_EQ(p.lostFrame(1'499 * kMs), LostFrame::LastGood);
	EXPECT_EQ(p.lostFrame(1'500 * kMs), LostFrame::Unavailable);
	EXPECT_EQ(p.losses(), 1);
}

TEST(ReconnectPolicy, ReopensBackOffAndAFrameEndsTheLoss)
{
	ReconnectPolicy p = configured();
	p.onFrame(0);
	ASSERT_TRUE(p.onFailure(500 * kMs));
	EXPECT_FALSE(p.reopenDue(700 * kMs));
	std::int64_t t = 750 * kMs;
	const int expected[] = { 500, 1000, 2000, 4000, 5000, 5000 };
	for (int delay : expected) {
		ASSERT_TRUE(p.reopenDue(t));
		p.onReopenFailed(t);
		EXPECT_EQ(p.retryDelayMs(), delay);
		EXPECT_FALSE(p.reopenDue(t + (delay - 1) * kMs));
		t += delay * kMs;
	}
	EXPECT_TRUE(p.onFrame(t));
	EXPECT_EQ(p.state(), CameraState::Streaming);
	EXPECT_EQ(p.retryDelayMs(), 250); // the next loss starts over
	EXPECT_FALSE(p.onFrame(t + 33 * kMs));
}

TEST(ReconnectPolicy, MissingAtStartShowsTheCardAtOnce)
{
	ReconnectPolicy p = configured();
	p.startLost(0);
	EXPECT_EQ(p.state(), CameraState::Lost);
	EXPECT_EQ(p.lostFrame(0), LostFrame::Unavailable); // no frame to hold
	EXPECT_TRUE(p.reopenDue(250 * kMs));
	EXPECT_FALSE(p.everHadFrame());
}

TEST(ReconnectPolicy, RefusesBadSettingsByName)
{
	ReconnectPolicy p;
	const Status s = p.configure({ 0, 1000, 250, 5000 });
	ASSERT_FALSE(s);
	EXPECT_EQ(s.message(), "camera reconnect: stallMs = 0: out of range, must be 1..60000");
	EXPECT_FALSE(p.configure({ 500, 1000, 250, 100 })); // max below first
}

} // namespace
} // namespace moodcam
