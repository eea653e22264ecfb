// A fixed pool of frame buffers handed out as move-only leases; no allocation after configure().
#pragma once

#include "core/base/image.hpp"
#include "core/base/status.hpp"

#include <atomic>
#include <cstdint>
#include <memory>

namespace moodcam {

// One frame: pixels in a pool slot plus what the loop knows about them.
struct Frame {
	ImageView image; // what the pipeline reads and edits
	std::uint64_t sequence = 0; // capture order, from 0
	std::int64_t captureNs = 0; // clock time when the source delivered it
	// Side by side (FramePool::configure): the left half, for the input as captured; image is
	// then the right half. Empty otherwise.
	ImageView original;
	ImageView whole; // what goes out: image, or both halves side by side (empty: image)
};

class FramePool;

// Owns one pool slot until destroyed or reset(); then the slot is free again.
class FrameLease
{
public:
	FrameLease() = default;
	FrameLease(FrameLease &&other) noexcept : pool_(other.pool_), index_(other.index_) { other.pool_ = nullptr; }
	FrameLease &operator=(FrameLease &&other) noexcept;
	FrameLease(const FrameLease &) = delete;
	FrameLease &operator=(const FrameLease &) = delete;
	~FrameLease() { reset(); }

	bool valid() const noexcept { return pool_ != nullptr; }
	explicit operator bool() const noexcept { return valid(); }
	Frame &frame() const noexcept;
	Frame *operator->() const noexcept { return &frame(); }
	int index() const noexcept { return index_; }
	void reset() noexcept;

private:
	friend class FramePool;
	FrameLease(FramePool *pool, int index) : pool_(pool), index_(index) {}

	FramePool *pool_ = nullptr;
	int index_ = -1;
};

class FramePool
{
public:
	static constexpr int kMaxFrames = 64;

	FramePool() = default;
	FramePool(const FramePool &) = delete;
	FramePool &operator=(const FramePool &) = delete;
	// All leases must be gone before the pool is destroyed or reconfigured.
	~FramePool() = default;

	// Allocates count buffers of the given shape. May fail on bad shape or count. sideBySide:
	// each buffer is twice as wide, image its right half and original its left (packed RGB
	// formats only).
	Status configure(PixelFormat format, int width, int height, int count, bool sideBySide = false);

	// A free slot, or an empty lease when all are out. Lock-free, allocation-free, thread-safe.
	FrameLease acquire() noexcept;

	int capacity() const noexcept { return count_; }
	int available() const noexcept;
	PixelFormat format() const noexcept { return format_; }
	int width() const noexcept { return width_; }
	int height() const noexcept { return height_; }

private:
	friend class FrameLease;
	void release(int index) noexcept;

	struct AlignedDelete {
		void operator()(std::uint8_t *p) const noexcept;
	};
	std::unique_ptr<std::uint8_t, AlignedDelete> storage_;
	Frame frames_[kMaxFrames];
	std::atomic<std::uint64_t> busy_ { 0 }; // bit i set: slot i leased
	int count_ = 0;
	PixelFormat format_ = PixelFormat::Bgr888;
	int width_ = 0;
	int height_ = 0;
};

} // namespace moodcam
