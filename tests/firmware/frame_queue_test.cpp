// FrameQueue: FIFO order, drop-oldest accounting, blocking push released by pop or close, drain after close.
#include "firmware/frame_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

using namespace moodcam;

namespace {

struct Pool {
	Pool() { EXPECT_TRUE(pool.configure(PixelFormat::Bgr888, 16, 2, 8).isOk()); }
	FrameLease lease(std::uint64_t seq)
	{
		FrameLease l = pool.acquire();
		l->sequence = seq;
		return l;
	}
	FramePool pool;
};

constexpr auto kShort = std::chrono::milliseconds(5);

} // namespace

TEST(FrameQueue, DropOldestKeepsTheNewestAndReturnsTheirSlots)
{
	Pool p;
	FrameQueue q(2);
	EXPECT_EQ(q.pushDropOldest(p.lease(0)), 0);
	EXPECT_EQ(q.pushDropOldest(p.lease(1)), 0);
	EXPECT_EQ(q.pushDropOldest(p.lease(2)), 1);
	EXPECT_EQ(q.pushDropOldest(p.lease(3)), 1);
	EXPECT_EQ(p.pool.available(), 6); // the two dropped frames are back in the pool
	FrameLease out;
	ASSERT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Frame);
	EXPECT_EQ(out->sequence, 2u);
	ASSERT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Frame);
	EXPECT_EQ(out->sequence, 3u);
	EXPECT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Timeout);
}

TEST(FrameQueue, BlockingPushWaitsForRoom)
{
	Pool p;
	FrameQueue q(1);
	ASSERT_TRUE(q.pushWait(p.lease(0)));
	std::atomic<bool> pushed { false };
	std::thread producer([&] {
		EXPECT_TRUE(q.pushWait(p.lease(1)));
		pushed = true;
	});
	std::this_thread::sleep_for(std::chrono::milliseconds(50));
	EXPECT_FALSE(pushed.load()) << "push must wait while the queue is full";
	FrameLease out;
	ASSERT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Frame);
	EXPECT_EQ(out->sequence, 0u);
	producer.join();
	EXPECT_TRUE(pushed.load());
	ASSERT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Frame);
	EXPECT_EQ(out->sequence, 1u);
}

TEST(FrameQueue, CloseReleasesABlockedPushAndDrainsBeforeClosed)
{
	Pool p;
	FrameQueue q(1);
	ASSERT_TRUE(q.pushWait(p.lease(7)));
	std::atomic<int> result { -1 };
	std::thread producer([&] { result = q.pushWait(p.lease(8)) ? 1 : 0; });
	std::this_thread::sleep_for(std::chrono::milliseconds(20));
	q.close();
	producer.join();
	EXPECT_EQ(result.load(), 0) << "a push into a closed queue reports failure";
	FrameLease out;
	ASSERT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Frame) << "what was queued before close is still delivered";
	EXPECT_EQ(out->sequence, 7u);
	EXPECT_EQ(q.pop(out, kShort), FrameQueue::PopResult::Closed);
}
