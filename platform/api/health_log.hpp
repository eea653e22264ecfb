// Where the periodic health record and service events go: the journal, or stderr without one.
#pragma once

#include <cstdint>

namespace moodcam {

inline constexpr int kMaxHealthStages = 12;

// One health record (every log.health_interval_s) over the interval since the previous one.
struct HealthRecord {
	double fps = 0.0; // frames processed per second
	double latencyMs = 0.0; // capture to end of pipeline, mean over the interval
	double maxLatencyMs = 0.0;
	std::int64_t frames = 0; // in this interval
	std::int64_t dropped = 0; // since start
	double tracking = 0.0; // fraction of frames with a face
	const char *expression = "neutral";
	bool cameraOk = true;
	int stageCount = 0;
	const char *stageNames[kMaxHealthStages] = {};
	double stageMs[kMaxHealthStages] = {}; // median over the window
};

enum class ServiceEvent {
	Started, // the frame loop is about to run
	Ready, // the first frame went through
	CameraLost,
	CameraBack,
	Stopped,
};

const char *serviceEventName(ServiceEvent event) noexcept;

class HealthLog
{
public:
	virtual ~HealthLog() = default;
	// Allocation-free; called from the pipeline thread.
	virtual void record(const HealthRecord &record) noexcept = 0;
	virtual void event(ServiceEvent event, const char *detail) noexcept = 0;
};

} // namespace moodcam
