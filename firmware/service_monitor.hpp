// Watches the frame loop for the service manager: READY=1 after the first frame, WATCHDOG=1 while
// frames flow, a STATUS= line each second, and a health record every health interval.
#pragma once

#include "core/base/expression.hpp"
#include "firmware/controls.hpp"
#include "firmware/frame_loop.hpp"
#include "platform/api/health_log.hpp"
#include "platform/api/service_notifier.hpp"

#include <array>
#include <atomic>

namespace moodcam {

struct ServiceMonitorSettings {
	double healthIntervalS = 10.0;
	double statusIntervalS = 1.0;
};

class ServiceMonitor final : public FrameObserver
{
public:
	// controls: the target expression and passthrough shown in STATUS= and health records.
	ServiceMonitor(ServiceNotifier &notifier, HealthLog &log, const FrameLoop &loop, const Controls &controls,
		       const ServiceMonitorSettings &settings);

	// Pipeline thread. Pings the watchdog at half its interval: only frames reach here, so a
	// stalled source or stage stops the pings and the manager restarts the service.
	void onFrame(const FrameContext &ctx, std::int64_t nowNs) noexcept override;

	std::int64_t healthRecords() const noexcept { return healthRecords_; }

private:
	void sendStatus(std::int64_t nowNs) noexcept;
	void sendHealth(std::int64_t nowNs) noexcept;

	ServiceNotifier &notifier_;
	HealthLog &log_;
	const FrameLoop &loop_;
	ServiceMonitorSettings settings_;
	const Controls &controls_;
	bool ready_ = false;
	bool lastFace_ = false;
	std::int64_t lastPingNs_ = 0, lastStatusNs_ = 0, lastHealthNs_ = 0;
	// This health interval.
	std::int64_t frames_ = 0, faces_ = 0, sourceProblemsAtStart_ = 0;
	double latencySumMs_ = 0.0, latencyMaxMs_ = 0.0;
	// Frames since the last status line, for its FPS.
	std::int64_t statusFrames_ = 0;
	std::int64_t healthRecords_ = 0;
	std::array<std::int64_t, DurationSeries::kWindow> scratch_ {};
};

} // namespace moodcam
