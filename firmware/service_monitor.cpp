// Readiness, watchdog, status and health records from the pipeline thread, allocation-free.
#include "firmware/service_monitor.hpp"

#include <cstdio>

namespace moodcam {

ServiceMonitor::ServiceMonitor(ServiceNotifier &notifier, HealthLog &log, const FrameLoop &loop, const Controls &controls,
			       const ServiceMonitorSettings &settings)
	: notifier_(notifier), log_(log), loop_(loop), settings_(settings), controls_(controls)
{}

void ServiceMonitor::onFrame(const FrameContext &ctx, std::int64_t nowNs) noexcept
{
	if (!ready_) {
		ready_ = true;
		notifier_.ready();
		log_.event(ServiceEvent::Ready, "first frame processed");
		lastPingNs_ = lastStatusNs_ = lastHealthNs_ = nowNs;
		const LoopCounters &c = loop_.counters();
		sourceProblemsAtStart_ = c.sourceErrors.load(std::memory_order_relaxed) + c.sourceTimeouts.load(std::memory_order_relaxed);
		if (notifier_.watchdogIntervalNs() > 0)
			notifier_.watchdog();
		return; // the intervals start here
	}
	++frames_;
	++statusFrames_;
	lastFace_ = ctx.face.found;
	faces_ += ctx.face.found ? 1 : 0;
	if (ctx.frame) {
		const double latencyMs = static_cast<double>(nowNs - ctx.frame->captureNs) * 1e-6;
		latencySumMs_ += latencyMs;
		latencyMaxMs_ = latencyMs > latencyMaxMs_ ? latencyMs : latencyMaxMs_;
	}
	const std::int64_t watchdogNs = notifier_.watchdogIntervalNs();
	if (watchdogNs > 0 && nowNs - lastPingNs_ >= watchdogNs / 2) {
		notifier_.watchdog();
		lastPingNs_ = nowNs;
	}
	if (static_cast<double>(nowNs - lastStatusNs_) >= settings_.statusIntervalS * 1e9)
		sendStatus(nowNs);
	if (static_cast<double>(nowNs - lastHealthNs_) >= settings_.healthIntervalS * 1e9)
		sendHealth(nowNs);
}

void ServiceMonitor::sendStatus(std::int64_t nowNs) noexcept
{
	const double fps = static_cast<double>(statusFrames_) * 1e9 / static_cast<double>(nowNs - lastStatusNs_);
	char text[128];
	const bool passthrough = controls_.passthrough.load(std::memory_order_relaxed);
	std::snprintf(text, sizeof text, "%.1f fps, expression %s%s, %s", fps,
		      expressionName(controls_.target.load(std::memory_order_relaxed)), passthrough ? " (passthrough)" : "",
		      lastFace_ ? "face tracked" : "no face");
	notifier_.status(text);
	lastStatusNs_ = nowNs;
	statusFrames_ = 0;
}

void ServiceMonitor::sendHealth(std::int64_t nowNs) noexcept
{
	const LoopCounters &c = loop_.counters();
	HealthRecord r;
	const double spanS = static_cast<double>(nowNs - lastHealthNs_) * 1e-9;
	r.frames = frames_;
	r.fps = spanS > 0.0 ? static_cast<double>(frames_) / spanS : 0.0;
	r.latencyMs = frames_ ? latencySumMs_ / static_cast<double>(frames_) : 0.0;
	r.maxLatencyMs = latencyMaxMs_;
	r.dropped = c.dropped.load(std::memory_order_relaxed);
	r.tracking = frames_ ? static_cast<double>(faces_) / static_cast<double>(frames_) : 0.0;
	r.expression = controls_.passthrough.load(std::memory_order_relaxed)
			       ? "passthrough"
			       : expressionName(controls_.target.load(std::memory_order_relaxed));
	const std::int64_t problems = c.sourceErrors.load(std::memory_order_relaxed) + c.sourceTimeouts.load(std::memory_order_relaxed);
	r.cameraOk = problems == sourceProblemsAtStart_ && !controls_.cameraLost.load(std::memory_order_relaxed);
	sourceProblemsAtStart_ = problems;
	const Pipeline &p = loop_.pipeline();
	r.stageCount = static_cast<int>(p.stageCount() < kMaxHealthStages ? p.stageCount() : kMaxHealthStages);
	for (int i = 0; i < r.stageCount; ++i) {
		r.stageNames[i] = p.stageName(static_cast<std::size_t>(i));
		r.stageMs[i] = p.stageTimes(static_cast<std::size_t>(i)).summarizeWindow(scratch_).medianMs;
	}
	log_.record(r);
	++healthRecords_;
	lastHealthNs_ = nowNs;
	frames_ = faces_ = 0;
	latencySumMs_ = latencyMaxMs_ = 0.0;
}

} // namespace moodcam
