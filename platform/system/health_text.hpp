// The one-line text form of health records and service events (stderr, log files, MESSAGE=).
//
//   health ts=1765594800.250 fps=29.97 latency_ms=12.30 max_latency_ms=20.10 frames=300 dropped=0
//          tracking=0.983 expression=happy camera=ok landmarks_ms=1.620
//   event ts=1765594790.000 event=camera_lost detail="camera 'imx708': timeout"
// ts is wall-clock seconds since the epoch, so a log file can be judged without its writer.
#pragma once

#include "platform/api/health_log.hpp"

#include <cstddef>
#include <memory>

namespace moodcam {

double wallClockSeconds() noexcept;

// Both write a NUL-terminated line (no newline) into buf, truncating if needed.
void formatHealthText(const HealthRecord &record, char *buf, std::size_t size) noexcept;
void formatEventText(ServiceEvent event, const char *detail, char *buf, std::size_t size) noexcept;

// "moodcam: <text>" lines on stderr: the log when there is no journal.
std::unique_ptr<HealthLog> makeStderrHealthLog();

} // namespace moodcam
