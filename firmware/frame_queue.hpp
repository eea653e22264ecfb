// A bounded queue of frame leases between two threads, with a blocking and a dropping push.
#pragma once

#include "core/base/fixed_vector.hpp"
#include "core/base/frame_pool.hpp"

#include <chrono>
#include <condition_variable>
#include <mutex>

namespace moodcam {

class FrameQueue
{
public:
	static constexpr int kMaxDepth = 8;

	enum class PopResult { Frame, Timeout, Closed };

	explicit FrameQueue(int depth = 2) : depth_(depth < 1 ? 1 : (depth > kMaxDepth ? kMaxDepth : depth)) {}

	int depth() const noexcept { return depth_; }

	// Waits while full (backpressure). False, dropping nothing, if the queue is closed meanwhile.
	bool pushWait(FrameLease &&lease)
	{
		std::unique_lock lock(mutex_);
		notFull_.wait(lock, [&] { return closed_ || static_cast<int>(ring_.size()) < depth_; });
		if (closed_)
			return false;
		ring_.push(std::move(lease));
		notEmpty_.notify_one();
		return true;
	}

	// Never waits: when full, the oldest frame is released to make room. Returns how many were dropped.
	int pushDropOldest(FrameLease &&lease)
	{
		int dropped = 0;
		FrameLease evicted;
		{
			std::lock_guard lock(mutex_);
			if (closed_)
				return 1;
			while (static_cast<int>(ring_.size()) >= depth_) {
				ring_.pop(evicted);
				evicted.reset();
				++dropped;
			}
			ring_.push(std::move(lease));
		}
		notEmpty_.notify_one();
		return dropped;
	}

	// Waits up to timeout for a frame. Closed only once closed and drained.
	PopResult pop(FrameLease &out, std::chrono::milliseconds timeout)
	{
		std::unique_lock lock(mutex_);
		if (!notEmpty_.wait_for(lock, timeout, [&] { return closed_ || !ring_.empty(); }))
			return PopResult::Timeout;
		if (ring_.empty())
			return PopResult::Closed;
		ring_.pop(out);
		notFull_.notify_one();
		return PopResult::Frame;
	}

	// No more pushes; poppers drain what is left.
	void close()
	{
		{
			std::lock_guard lock(mutex_);
			closed_ = true;
		}
		notEmpty_.notify_all();
		notFull_.notify_all();
	}

private:
	const int depth_;
	std::mutex mutex_;
	std::condition_variable notEmpty_, notFull_;
	FixedRing<FrameLease, kMaxDepth> ring_;
	bool closed_ = false;
};

} // namespace moodcam
