// Health verdicts: our health/event records plus systemd's own lines about the unit.
#include "tools/health/health_check.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>

namespace moodcam {

namespace {

// The value of " key=" in text, or "" (values end at a space).
std::string field(const std::string &text, const std::string &key)
{
	const std::string k = key + "=";
	std::size_t at = text.find(k);
	while (at != std::string::npos && at > 0 && text[at - 1] != ' ')
		at = text.find(k, at + 1);
	if (at == std::string::npos)
		return {};
	const std::size_t from = at + k.size();
	return text.substr(from, text.find(' ', from) - from);
}

bool has(const std::string &text, const char *what) { return text.find(what) != std::string::npos; }

std::string clockText(double ts)
{
	if (ts < 0)
		return "an unknown time";
	const std::time_t t = static_cast<std::time_t>(ts);
	std::tm tm {};
	gmtime_r(&t, &tm);
	char buf[32];
	std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S UTC", &tm);
	return buf;
}

std::string number(double v, const char *format = "%.1f")
{
	char buf[32];
	std::snprintf(buf, sizeof buf, format, v);
	return buf;
}

} // namespace

std::vector<LogLine> parseLogText(const std::string &text)
{
	std::vector<LogLine> lines;
	std::istringstream in(text);
	std::string line;
	double last = -1.0;
	while (std::getline(in, line)) {
		if (line.empty())
			continue;
		const std::string ts = field(line, "ts");
		char *end = nullptr;
		const double v = ts.empty() ? -1.0 : std::strtod(ts.c_str(), &end);
		if (!ts.empty() && end && *end == '\0')
			last = v;
		lines.push_back({ last, line });
	}
	return lines;
}

HealthVerdict judgeHealth(const std::vector<LogLine> &lines, double nowS, double windowS, double minFps)
{
	HealthVerdict v;
	const std::string window = number(windowS / 60.0, "%.0f") + " min";
	int starts = 0, restarts = 0;
	double watchdogAt = -1, lostAt = -1, lowFpsAt = -1, lowFps = 1e9, minSeen = 1e9, maxSeen = 0;
	bool cameraBack = false;
	for (const LogLine &l : lines) {
		if (l.ts >= 0 && (l.ts < nowS - windowS || l.ts > nowS + 1.0))
			continue;
		const std::string &t = l.text;
		if (has(t, "moodcam.service") && has(t, "Watchdog timeout")) {
			if (watchdogAt < 0)
				watchdogAt = l.ts;
		} else if (has(t, "moodcam.service") && (has(t, "Scheduled restart job") || has(t, "restart counter is at"))) {
			++restarts;
		} else if (has(t, "event ts=")) {
			const std::string e = field(t, "event");
			if (e == "started")
				++starts;
			else if (e == "camera_lost" && lostAt < 0)
				lostAt = l.ts, cameraBack = false;
			else if (e == "camera_back")
				cameraBack = true;
		} else if (has(t, "health ts=")) {
			++v.records;
			const double fps = std::strtod(field(t, "fps").c_str(), nullptr);
			minSeen = std::min(minSeen, fps), maxSeen = std::max(maxSeen, fps);
			if (fps < minFps && fps < lowFps)
				lowFps = fps, lowFpsAt = l.ts;
			if (field(t, "camera") == "lost" && lostAt < 0)
				lostAt = l.ts;
		}
	}
	restarts = std::max(restarts, starts - 1);
	if (watchdogAt >= 0)
		v.reason = "watchdog fired at " + clockText(watchdogAt) + ": the frame loop stalled and systemd killed it";
	else if (restarts > 0)
		v.reason = "service restarted " + std::to_string(restarts) + " time(s) in the last " + window;
	else if (lostAt >= 0)
		v.reason = std::string("camera lost at ") + clockText(lostAt) + (cameraBack ? " (it came back)" : "");
	else if (lowFpsAt >= 0)
		v.reason = "FPS fell to " + number(lowFps) + " at " + clockText(lowFpsAt) + " (minimum " + number(minFps) + ")";
	else if (v.records == 0)
		v.reason = "no health record in the last " + window + " (is moodcam running?)";
	else {
		v.healthy = true;
		v.reason = "ok: " + std::to_string(v.records) + " health records in the last " + window + ", FPS " + number(minSeen) +
			   " to " + number(maxSeen);
	}
	return v;
}

} // namespace moodcam
