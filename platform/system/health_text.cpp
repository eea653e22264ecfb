// Text health records and the stderr log.
#include "platform/system/health_text.hpp"

#include <chrono>
#include <cstdio>

namespace moodcam {

const char *serviceEventName(ServiceEvent event) noexcept
{
	switch (event) {
	case ServiceEvent::Started:
		return "started";
	case ServiceEvent::Ready:
		return "ready";
	case ServiceEvent::CameraLost:
		return "camera_lost";
	case ServiceEvent::CameraBack:
		return "camera_back";
	case ServiceEvent::Stopped:
		return "stopped";
	}
	return "unknown";
}

double wallClockSeconds() noexcept
{
	using namespace std::chrono;
	return duration<double>(system_clock::now().time_since_epoch()).count();
}

void formatHealthText(const HealthRecord &r, char *buf, std::size_t size) noexcept
{
	int n = std::snprintf(buf, size,
			      "health ts=%.3f fps=%.2f latency_ms=%.2f max_latency_ms=%.2f frames=%lld dropped=%lld tracking=%.3f "
			      "expression=%s camera=%s",
			      wallClockSeconds(), r.fps, r.latencyMs, r.maxLatencyMs, static_cast<long long>(r.frames),
			      static_cast<long long>(r.dropped), r.tracking, r.expression, r.cameraOk ? "ok" : "lost");
	for (int i = 0; i < r.stageCount && i < kMaxHealthStages && n > 0 && static_cast<std::size_t>(n) < size; ++i)
		n += std::snprintf(buf + n, size - static_cast<std::size_t>(n), " %s_ms=%.3f", r.stageNames[i], r.stageMs[i]);
}

void formatEventText(ServiceEvent event, const char *detail, char *buf, std::size_t size) noexcept
{
	std::snprintf(buf, size, "event ts=%.3f event=%s detail=\"%s\"", wallClockSeconds(), serviceEventName(event), detail ? detail : "");
}

namespace {

class StderrHealthLog final : public HealthLog
{
public:
	void record(const HealthRecord &r) noexcept override
	{
		char line[1024];
		formatHealthText(r, line, sizeof line);
		std::fprintf(stderr, "moodcam: %s\n", line);
	}
	void event(ServiceEvent e, const char *detail) noexcept override
	{
		char line[512];
		formatEventText(e, detail, line, sizeof line);
		std::fprintf(stderr, "moodcam: %s\n", line);
	}
};

} // namespace

std::unique_ptr<HealthLog> makeStderrHealthLog() { return std::make_unique<StderrHealthLog>(); }

} // namespace moodcam
