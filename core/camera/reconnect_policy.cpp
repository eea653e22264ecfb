// Camera loss, hold, card and back-off timing.
#include "core/camera/reconnect_policy.hpp"

#include <string>

namespace moodcam {

namespace {
constexpr std::int64_t kMs = 1'000'000;
}

Status ReconnectPolicy::configure(const ReconnectSettings &s)
{
	auto range = [](const char *name, int v, int lo, int hi) -> Status {
		if (v < lo || v > hi)
			return invalidArgument(std::string("camera reconnect: ") + name + " = " + std::to_string(v) +
					       ": out of range, must be " + std::to_string(lo) + ".." + std::to_string(hi));
		return {};
	};
	MOODCAM_TRY(range("stallMs", s.stallMs, 1, 60'000));
	MOODCAM_TRY(range("holdLastMs", s.holdLastMs, 0, 60'000));
	MOODCAM_TRY(range("firstRetryMs", s.firstRetryMs, 1, 60'000));
	MOODCAM_TRY(range("maxRetryMs", s.maxRetryMs, s.firstRetryMs, 600'000));
	settings_ = s;
	*this = ReconnectPolicy {};
	settings_ = s;
	retryMs_ = s.firstRetryMs;
	return {};
}

void ReconnectPolicy::startLost(std::int64_t nowNs) noexcept
{
	state_ = CameraState::Lost;
	lostNs_ = nowNs;
	nextRetryNs_ = nowNs + settings_.firstRetryMs * kMs;
	retryMs_ = settings_.firstRetryMs;
	++losses_;
}

bool ReconnectPolicy::onFrame(std::int64_t nowNs) noexcept
{
	lastFrameNs_ = nowNs;
	firstFailureNs_ = -1;
	if (state_ != CameraState::Lost)
		return false;
	state_ = CameraState::Streaming;
	retryMs_ = settings_.firstRetryMs;
	return true;
}

bool ReconnectPolicy::onFailure(std::int64_t nowNs) noexcept
{
	if (state_ == CameraState::Lost)
		return false;
	if (firstFailureNs_ < 0)
		firstFailureNs_ = nowNs;
	// Measured from the last frame (or the first failure when there never was one).
	const std::int64_t since = lastFrameNs_ >= 0 ? lastFrameNs_ : firstFailureNs_;
	if (nowNs - since < settings_.stallMs * kMs)
		return false;
	state_ = CameraState::Lost;
	lostNs_ = nowNs;
	nextRetryNs_ = nowNs + settings_.firstRetryMs * kMs;
	retryMs_ = settings_.firstRetryMs;
	++losses_;
	return true;
}

bool ReconnectPolicy::reopenDue(std::int64_t nowNs) const noexcept { return state_ == CameraState::Lost && nowNs >= nextRetryNs_; }

void ReconnectPolicy::onReopenFailed(std::int64_t nowNs) noexcept
{
	retryMs_ = retryMs_ * 2 > settings_.maxRetryMs ? settings_.maxRetryMs : retryMs_ * 2;
	nextRetryNs_ = nowNs + retryMs_ * kMs;
}

LostFrame ReconnectPolicy::lostFrame(std::int64_t nowNs) const noexcept
{
	if (lastFrameNs_ >= 0 && nowNs - lostNs_ < settings_.holdLastMs * kMs)
		return LostFrame::LastGood;
	return LostFrame::Unavailable;
}

} // namespace moodcam
