// Frame pool: fixed capacity, leases return their slot, concurrent use never double-leases.
#include "core/base/frame_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

using namespace moodcam;

TEST(FramePool, HandsOutEachSlotOnceUntilReturned)
{
	FramePool pool;
	ASSERT_TRUE(pool.configure(PixelFormat::Bgr888, 64, 32, 3).isOk());
	FrameLease a = pool.acquire(), b = pool.acquire(), c = pool.acquire();
	ASSERT_TRUE(a && b && c);
	EXPECT_NE(a.index(), b.index());
	EXPECT_NE(b.index(), c.index());
	EXPECT_FALSE(pool.acquire().valid());
	EXPECT_EQ(pool.available(), 0);
	b.reset();
	EXPECT_EQ(pool.available(), 1);
	FrameLease d = pool.acquire();
	ASSERT_TRUE(d);
	EXPECT_EQ(d->image.width, 64);
	EXPECT_EQ(d->image.strides[0], 64u * 3);
}

TEST(FramePool, MovedLeaseKeepsTheSlotAndTheOldOneIsEmpty)
{
	FramePool pool;
	ASSERT_TRUE(pool.configure(PixelFormat::Nv12, 32, 16, 1).isOk());
	FrameLease a = pool.acquire();
	const int index = a.index();
	FrameLease b = std::move(a);
	EXPECT_FALSE(a.valid());
	EXPECT_EQ(b.index(), index);
	EXPECT_EQ(pool.available(), 0);
	EXPECT_EQ(b->image.planes[1], b->image.planes[0] + 32 * 16);
	{
		FrameLease c = std::move(b);
	}
	EXPECT_EQ(pool.available(), 1);
}

TEST(FramePool, SlotsDoNotOverlapAndAreAligned)
{
	FramePool pool;
	ASSERT_TRUE(pool.configure(PixelFormat::Rgb888, 30, 10, 4).isOk());
	std::vector<FrameLease> leases;
	for (int i = 0; i < 4; ++i)
		leases.push_back(pool.acquire());
	for (int i = 0; i < 4; ++i) {
		EXPECT_EQ(reinterpret_cast<std::uintptr_t>(leases[i]->image.planes[0]) % 64, 0u);
		std::fill(leases[i]->image.planes[0], leases[i]->image.planes[0] + 900, static_cast<std::uint8_t>(i));
	}
	for (int i = 0; i < 4; ++i)
		for (int k = 0; k < 900; ++k)
			ASSERT_EQ(leases[i]->image.planes[0][k], i);
}

TEST(FramePool, RejectsBadShapesAndCounts)
{
	FramePool pool;
	EXPECT_FALSE(pool.configure(PixelFormat::Bgr888, 64, 32, 0).isOk());
	EXPECT_FALSE(pool.configure(PixelFormat::Bgr888, 64, 32, FramePool::kMaxFrames + 1).isOk());
	const Status s = pool.configure(PixelFormat::Nv12, 33, 16, 2);
	EXPECT_FALSE(s.isOk());
	EXPECT_NE(s.message().find("33x16"), std::string::npos) << s.message();
}

TEST(FramePool, ConcurrentAcquireNeverSharesASlot)
{
	FramePool pool;
	ASSERT_TRUE(pool.configure(PixelFormat::Bgr888, 16, 2, 8).isOk());
	std::atomic<int> owners[8] = {};
	std::atomic<bool> clash { false };
	auto worker = [&] {
		for (int i = 0; i < 20000; ++i) {
			FrameLease l = pool.acquire();
			if (!l)
				continue;
			if (owners[l.index()].fetch_add(1) != 0)
				clash = true;
			owners[l.index()].fetch_sub(1);
		}
	};
	std::thread t1(worker), t2(worker), t3(worker);
	t1.join();
	t2.join();
	t3.join();
	EXPECT_FALSE(clash.load());
	EXPECT_EQ(pool.available(), 8);
}
