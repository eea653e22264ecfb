// Keeps a live camera's output going through timeouts and unplugs: the last good frame, then a
// "camera unavailable" card, at the camera's frame rate, while the camera is reopened with back-off.
#pragma once

#include "core/base/clock.hpp"
#include "core/base/owned_image.hpp"
#include "core/camera/reconnect_policy.hpp"
#include "platform/api/camera_source.hpp"
#include "platform/api/health_log.hpp"

#include <atomic>
#include <functional>
#include <memory>

namespace moodcam {

// Makes a fresh, unopened camera source (each reopen starts from scratch).
using SourceMaker = std::function<std::unique_ptr<CameraSource>()>;
// Draws the "camera unavailable" card into a BGR888 view.
using CardPainter = void (*)(const ImageView &bgr);

struct ResilientSettings {
	ReconnectSettings reconnect;
	// Frame shape to run with when the camera is missing at start (0 × 0: then it is an error).
	int width = 0;
	int height = 0;
	double fps = 30.0;
};

class ResilientSource final : public CameraSource
{
public:
	// log and lostFlag may be null. painter draws the card.
	ResilientSource(SourceMaker maker, const ResilientSettings &settings, Clock &clock, CardPainter painter, HealthLog *log,
			std::atomic<bool> *lostFlag);

	// Opens the camera. If it is not there but a frame size is configured, starts in the lost
	// state (the card) and keeps trying; otherwise returns the camera's error.
	Status open() override;
	const SourceInfo &info() const noexcept override { return info_; }
	ReadResult read(const ImageView &dst) noexcept override;
	std::int64_t lastTimestampNs() const noexcept override { return lastNs_; }
	const char *lastError() const noexcept override { return error_.c_str(); }
	void interrupt() noexcept override;

	CameraState state() const noexcept { return policy_.state(); }
	std::int64_t reopenAttempts() const noexcept { return reopens_; }

private:
	ReadResult readInner(const ImageView &dst, std::int64_t nowNs) noexcept;
	ReadResult fillLost(const ImageView &dst, std::int64_t nowNs) noexcept;
	void waitForSlot(std::int64_t nowNs) noexcept; // until the next frame time at the camera's rate
	void tryReopen(std::int64_t nowNs) noexcept;
	void setLost(bool lost, const char *detail) noexcept;

	SourceMaker maker_;
	ResilientSettings settings_;
	Clock &clock_;
	CardPainter painter_;
	HealthLog *log_;
	std::atomic<bool> *lostFlag_;
	ReconnectPolicy policy_;
	std::unique_ptr<CameraSource> inner_;
	SourceInfo info_;
	ErrorText error_;
	OwnedImage last_; // the last good frame, in the loop's format
	OwnedImage card_; // the card, in the loop's format
	OwnedImage cardBgr_;
	std::int64_t periodNs_ = 33'333'333;
	std::int64_t nextSlotNs_ = -1;
	std::int64_t lastNs_ = -1;
	std::int64_t reopens_ = 0;
	std::atomic<bool> interrupted_ { false };
};

} // namespace moodcam
