// PacedSource: a fixed frame schedule on the loop's clock, slept in short steps so a stop is quick.
#include "firmware/paced_source.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace moodcam {

namespace {
constexpr std::int64_t kSleepStepNs = 20'000'000; // how soon a stop ends a wait
}

PacedSource::PacedSource(std::unique_ptr<CameraSource> inner, double fps, Clock &clock)
	: inner_(std::move(inner)), periodNs_(static_cast<std::int64_t>(std::llround(1e9 / std::max(fps, 1.0)))), clock_(clock)
{}

Status PacedSource::open()
{
	MOODCAM_TRY(inner_->open());
	info_ = inner_->info();
	info_.fps = 1e9 / static_cast<double>(periodNs_);
	info_.live = true;
	info_.description += " (paced at " + std::to_string(static_cast<int>(std::lround(info_.fps))) + " fps)";
	return Status::ok();
}

ReadResult PacedSource::read(const ImageView &dst) noexcept
{
	std::int64_t now = clock_.nowNs();
	if (nextNs_ < 0 || now > nextNs_ + periodNs_) {
		if (nextNs_ >= 0)
			++restarts_;
		nextNs_ = now;
	}
	while (now < nextNs_) {
		if (interrupted_.load(std::memory_order_relaxed))
			return ReadResult::End;
		clock_.sleepUntilNs(std::min(nextNs_, now + kSleepStepNs));
		now = clock_.nowNs();
	}
	lastNs_ = nextNs_;
	nextNs_ += periodNs_;
	return inner_->read(dst);
}

void PacedSource::interrupt() noexcept
{
	interrupted_.store(true, std::memory_order_relaxed);
	inner_->interrupt();
}

} // namespace moodcam
