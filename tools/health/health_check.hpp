// The health verdict over a stretch of moodcam's log: records in, one line and a pass/fail out.
#pragma once

#include <string>
#include <vector>

namespace moodcam {

struct LogLine {
	double ts = -1.0; // wall-clock seconds; < 0 when the line carries none
	std::string text;
};

struct HealthVerdict {
	bool healthy = false;
	std::string reason; // one line
	int records = 0; // health records in the window
};

// Splits a log file's text into lines; a line's ts is its "ts=" field, else the previous line's.
std::vector<LogLine> parseLogText(const std::string &text);

// Judges the lines with ts in [nowS − windowS, nowS]. Unhealthy when the watchdog fired, the
// service restarted, the camera was lost, FPS fell below minFps, or no health record is there.
HealthVerdict judgeHealth(const std::vector<LogLine> &lines, double nowS, double windowS, double minFps);

} // namespace moodcam
