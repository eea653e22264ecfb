// FixedVector and FixedRing: capacity is a hard limit, lifetimes are exact, order is FIFO.
#include "core/base/fixed_vector.hpp"

#include <gtest/gtest.h>

#include <memory>

using namespace moodcam;

TEST(FixedVector, RefusesPushBeyondCapacity)
{
	FixedVector<int, 3> v;
	EXPECT_TRUE(v.pushBack(1));
	EXPECT_TRUE(v.pushBack(2));
	EXPECT_TRUE(v.pushBack(3));
	EXPECT_FALSE(v.pushBack(4));
	ASSERT_EQ(v.size(), 3u);
	EXPECT_EQ(v[2], 3);
	int sum = 0;
	for (int x : v)
		sum += x;
	EXPECT_EQ(sum, 6);
}

TEST(FixedVector, DestroysWhatItHolds)
{
	auto counter = std::make_shared<int>(0);
	{
		FixedVector<std::shared_ptr<int>, 4> v;
		v.pushBack(counter);
		v.pushBack(counter);
		EXPECT_EQ(counter.use_count(), 3);
		v.popBack();
		EXPECT_EQ(counter.use_count(), 2);
		FixedVector<std::shared_ptr<int>, 4> copy = v;
		EXPECT_EQ(counter.use_count(), 3);
	}
	EXPECT_EQ(counter.use_count(), 1);
}

TEST(FixedRing, IsFirstInFirstOutAcrossWrapAround)
{
	FixedRing<int, 3> r;
	int out = 0;
	EXPECT_FALSE(r.pop(out));
	for (int round = 0; round < 5; ++round) {
		EXPECT_TRUE(r.push(round * 10 + 1));
		EXPECT_TRUE(r.push(round * 10 + 2));
		ASSERT_TRUE(r.pop(out));
		EXPECT_EQ(out, round * 10 + 1);
		ASSERT_TRUE(r.pop(out));
		EXPECT_EQ(out, round * 10 + 2);
	}
	EXPECT_TRUE(r.push(1));
	EXPECT_TRUE(r.push(2));
	EXPECT_TRUE(r.push(3));
	EXPECT_FALSE(r.push(4));
	EXPECT_TRUE(r.full());
}
