// Frame pool: slots tracked by one atomic bit mask, so acquire/release never lock or allocate.
#include "core/base/frame_pool.hpp"

#include <bit>
#include <cassert>
#include <new>
#include <string>

namespace moodcam {

namespace {
constexpr std::size_t kSlotAlign = 64; // cache line; keeps SIMD rows aligned
}

void FramePool::AlignedDelete::operator()(std::uint8_t *p) const noexcept { ::operator delete[](p, std::align_val_t(kSlotAlign)); }

FrameLease &FrameLease::operator=(FrameLease &&other) noexcept
{
	if (this != &other) {
		reset();
		pool_ = other.pool_;
		index_ = other.index_;
		other.pool_ = nullptr;
	}
	return *this;
}

Frame &FrameLease::frame() const noexcept
{
	assert(pool_);
	return pool_->frames_[index_];
}

void FrameLease::reset() noexcept
{
	if (pool_) {
		pool_->release(index_);
		pool_ = nullptr;
		index_ = -1;
	}
}

Status FramePool::configure(PixelFormat format, int width, int height, int count, bool sideBySide)
{
	assert(busy_.load() == 0 && "reconfigured while leases are out");
	if (count < 1 || count > kMaxFrames)
		return invalidArgument("frame pool size " + std::to_string(count) + " is outside 1.." + std::to_string(kMaxFrames));
	if (!sizeValidFor(format, width, height))
		return invalidArgument("frame size " + std::to_string(width) + "x" + std::to_string(height) + " is not valid for " +
				       pixelFormatName(format));
	if (sideBySide && format != PixelFormat::Bgr888 && format != PixelFormat::Rgb888)
		return invalidArgument(std::string("side-by-side frames need a packed RGB format, not ") + pixelFormatName(format));
	const int storedWidth = sideBySide ? 2 * width : width;
	const std::size_t bytes = imageBytes(format, storedWidth, height);
	const std::size_t slotBytes = (bytes + kSlotAlign - 1) / kSlotAlign * kSlotAlign;
	storage_.reset(
		static_cast<std::uint8_t *>(::operator new[](slotBytes *static_cast<std::size_t>(count), std::align_val_t(kSlotAlign))));
	for (int i = 0; i < count; ++i) {
		Frame &f = frames_[i];
		f = Frame {};
		f.whole = packedView(storage_.get() + slotBytes * static_cast<std::size_t>(i), format, storedWidth, height);
		f.image = f.whole;
		if (sideBySide) {
			f.original = f.whole;
			f.original.width = width;
			f.image = f.original;
			f.image.planes[0] += 3 * static_cast<std::size_t>(width);
		}
	}
	count_ = count;
	format_ = format;
	width_ = width;
	height_ = height;
	busy_.store(0);
	return Status::ok();
}

FrameLease FramePool::acquire() noexcept
{
	const std::uint64_t all = count_ == 64 ? ~std::uint64_t { 0 } : ((std::uint64_t { 1 } << count_) - 1);
	std::uint64_t busy = busy_.load(std::memory_order_relaxed);
	for (;;) {
		const std::uint64_t free = ~busy & all;
		if (free == 0)
			return {};
		const int index = std::countr_zero(free);
		const std::uint64_t bit = std::uint64_t { 1 } << index;
		if (busy_.compare_exchange_weak(busy, busy | bit, std::memory_order_acquire, std::memory_order_relaxed))
			return FrameLease(this, index);
	}
}

int FramePool::available() const noexcept { return count_ - std::popcount(busy_.load(std::memory_order_relaxed)); }

void FramePool::release(int index) noexcept { busy_.fetch_and(~(std::uint64_t { 1 } << index), std::memory_order_release); }

} // namespace moodcam
