// Resilient camera: forwards frames, detects a loss, shows the hold frame and the card, reopens.
#include "firmware/resilient_source.hpp"

#include "core/base/color_convert.hpp"

#include <cstdio>

namespace moodcam {

namespace {
constexpr std::int64_t kSliceNs = 20'000'000;
}

ResilientSource::ResilientSource(SourceMaker maker, const ResilientSettings &settings, Clock &clock, CardPainter painter, HealthLog *log,
				 std::atomic<bool> *lostFlag)
	: maker_(std::move(maker)), settings_(settings), clock_(clock), painter_(painter), log_(log), lostFlag_(lostFlag)
{}

Status ResilientSource::open()
{
	MOODCAM_TRY(policy_.configure(settings_.reconnect));
	std::unique_ptr<CameraSource> first = maker_();
	Status opened = first ? first->open() : unavailable("camera: no source");
	if (opened.isOk()) {
		info_ = first->info();
		inner_ = std::move(first);
	} else {
		if (settings_.width <= 0 || settings_.height <= 0)
			return opened;
		// Start without the camera: the output runs (the card) while we keep trying.
		info_ = { settings_.width, settings_.height, settings_.fps, true, -1, "camera (not there yet: " + opened.message() + ")" };
		error_.set("%s", opened.message().c_str());
		policy_.startLost(clock_.nowNs());
		setLost(true, opened.message().c_str());
	}
	info_.live = true;
	periodNs_ = static_cast<std::int64_t>(1e9 / (info_.fps > 0 ? info_.fps : 30.0));
	return {};
}

void ResilientSource::setLost(bool lost, const char *detail) noexcept
{
	if (lostFlag_)
		lostFlag_->store(lost, std::memory_order_relaxed);
	if (log_)
		log_->event(lost ? ServiceEvent::CameraLost : ServiceEvent::CameraBack, detail);
}

void ResilientSource::interrupt() noexcept
{
	interrupted_.store(true);
	if (inner_)
		inner_->interrupt();
}

ReadResult ResilientSource::read(const ImageView &dst) noexcept
{
	if (dst.width != info_.width || dst.height != info_.height) {
		error_.set("camera: frame buffer is %dx%d, the camera gives %dx%d", dst.width, dst.height, info_.width, info_.height);
		return ReadResult::Error;
	}
	const std::int64_t now = clock_.nowNs();
	if (policy_.state() == CameraState::Streaming && inner_)
		return readInner(dst, now);
	if (policy_.reopenDue(now))
		tryReopen(now);
	if (policy_.state() == CameraState::Streaming) {
		// The reopened camera delivered: that frame is in last_.
		convertImage(last_.view(), dst);
		return ReadResult::Frame;
	}
	return fillLost(dst, now);
}

ReadResult ResilientSource::readInner(const ImageView &dst, std::int64_t nowNs) noexcept
{
	const ReadResult r = inner_->read(dst);
	if (r == ReadResult::Frame) {
		if (!last_.view().sameShape(dst))
			last_ = OwnedImage(dst.format, dst.width, dst.height); // first frame (or format change): not per frame
		copyImage(dst, last_.view());
		lastNs_ = inner_->lastTimestampNs();
		policy_.onFrame(clock_.nowNs());
		nextSlotNs_ = -1;
		return r;
	}
	if (r == ReadResult::End)
		return r;
	error_.set("%s", inner_->lastError());
	if (!policy_.onFailure(nowNs)) {
		// A hiccup: the loop counts it. At the camera's pace, one per frame time: a device that is
		// gone fails every call at once (ENODEV), and would spend the loop's error budget in a
		// millisecond, long before the stall that makes it lost.
		waitForSlot(nowNs);
		return r;
	}
	char detail[300];
	std::snprintf(detail, sizeof detail, "%s", *inner_->lastError() ? inner_->lastError() : "no frames");
	inner_.reset(); // release the device so a replug can take it
	setLost(true, detail);
	return fillLost(dst, nowNs);
}

void ResilientSource::tryReopen(std::int64_t nowNs) noexcept
{
	++reopens_;
	std::unique_ptr<CameraSource> next;
	try {
		next = maker_();
	} catch (...) {
		next.reset();
	}
	if (next && next->open().isOk() && next->info().width == info_.width && next->info().height == info_.height) {
		if (last_.view().empty() || last_.view().width != info_.width)
			last_ = OwnedImage(PixelFormat::Bgr888, info_.width, info_.height);
		// Back only once a frame arrives (a camera that opens but never delivers is still lost).
		for (int attempt = 0; attempt < 3; ++attempt) {
			const ReadResult r = next->read(last_.view());
			if (r == ReadResult::Frame) {
				inner_ = std::move(next);
				lastNs_ = inner_->lastTimestampNs();
				policy_.onFrame(clock_.nowNs());
				setLost(false, inner_->info().description.c_str());
				return;
			}
			if (r != ReadResult::Timeout)
				break;
		}
	}
	policy_.onReopenFailed(nowNs);
}

void ResilientSource::waitForSlot(std::int64_t nowNs) noexcept
{
	if (nextSlotNs_ < 0 || nextSlotNs_ < nowNs - periodNs_)
		nextSlotNs_ = nowNs;
	while (!interrupted_.load(std::memory_order_relaxed) && clock_.nowNs() < nextSlotNs_)
		clock_.sleepUntilNs(std::min(nextSlotNs_, clock_.nowNs() + kSliceNs));
	nextSlotNs_ += periodNs_;
}

ReadResult ResilientSource::fillLost(const ImageView &dst, std::int64_t nowNs) noexcept
{
	// Frames at the camera's rate, so the call (and the watchdog) sees a steady stream.
	waitForSlot(nowNs);
	lastNs_ = clock_.nowNs();
	if (policy_.lostFrame(nowNs) == LostFrame::LastGood && last_.view().sameShape(dst)) {
		copyImage(last_.view(), dst);
		return ReadResult::Frame;
	}
	if (!card_.view().sameShape(dst)) {
		cardBgr_ = OwnedImage(PixelFormat::Bgr888, dst.width, dst.height); // once per loss at most
		painter_(cardBgr_.view());
		card_ = OwnedImage(dst.format, dst.width, dst.height);
		convertImage(cardBgr_.view(), card_.view());
	}
	copyImage(card_.view(), dst);
	return ReadResult::Frame;
}

} // namespace moodcam
