// What the box shows while its camera is gone, and when it tries to get it back: a pure state
// machine fed with read outcomes and times, so the reconnect logic is tested without a camera.
//
//   Streaming ──(no frame for stallMs)──► Lost: repeat the last good frame for holdLastMs,
//                                         then the "camera unavailable" card;
//                                         reopen at firstRetryMs, doubling to maxRetryMs
//   Lost ──(a reopen succeeds and a frame arrives)──► Streaming
#pragma once

#include "core/base/status.hpp"

#include <cstdint>

namespace moodcam {

struct ReconnectSettings {
	int stallMs = 500; // read failures for this long mean the camera is lost
	int holdLastMs = 1000; // then the last good frame is shown this long
	int firstRetryMs = 250;
	int maxRetryMs = 5000;
};

enum class CameraState : std::uint8_t {
	Streaming,
	Lost,
};

// What the source should hand on for this frame slot while Lost.
enum class LostFrame : std::uint8_t {
	LastGood,
	Unavailable,
};

class ReconnectPolicy
{
public:
	Status configure(const ReconnectSettings &settings);

	// The camera was not there to begin with: lost from nowNs, first reopen after firstRetryMs.
	void startLost(std::int64_t nowNs) noexcept;
	// A frame arrived. Returns true when this ends a loss (the camera is back).
	bool onFrame(std::int64_t nowNs) noexcept;
	// A read failed or timed out. Returns true when this starts a loss.
	bool onFailure(std::int64_t nowNs) noexcept;
	// While Lost: true when a reopen is due now; call onReopenFailed() if it fails.
	bool reopenDue(std::int64_t nowNs) const noexcept;
	void onReopenFailed(std::int64_t nowNs) noexcept;
	// While Lost: the frame to show at nowNs.
	LostFrame lostFrame(std::int64_t nowNs) const noexcept;

	CameraState state() const noexcept { return state_; }
	bool everHadFrame() const noexcept { return lastFrameNs_ >= 0; }
	int retryDelayMs() const noexcept { return retryMs_; }
	std::int64_t losses() const noexcept { return losses_; }

private:
	ReconnectSettings settings_;
	CameraState state_ = CameraState::Streaming;
	std::int64_t lastFrameNs_ = -1;
	std::int64_t firstFailureNs_ = -1; // of the current run of failures
	std::int64_t lostNs_ = 0;
	std::int64_t nextRetryNs_ = 0;
	int retryMs_ = 0;
	std::int64_t losses_ = 0;
};

} // namespace moodcam
