// Renders the frame loop's counters and time series as one line of JSON.
#include "firmware/stats_report.hpp"

#include <cstdio>

namespace moodcam {

namespace {

std::string number(double v)
{
	char buf[64];
	std::snprintf(buf, sizeof(buf), "%.3f", v);
	return buf;
}

std::string timing(const DurationSeries &series, const Stage *stage = nullptr)
{
	const DurationSummary s = series.summarize();
	std::string j = "{\"count\":" + std::to_string(s.count) + ",\"median_ms\":" + number(s.medianMs) +
			",\"p99_ms\":" + number(s.p99Ms) + ",\"max_ms\":" + number(s.maxMs);
	StageCounter counters[8];
	const int n = stage ? stage->counters(counters, 8) : 0;
	for (int i = 0; i < n; ++i)
		j += ",\"" + std::string(counters[i].name) + "\":" + std::to_string(counters[i].value);
	return j + "}";
}

} // namespace

std::string statsJson(const FrameLoop &loop)
{
	const LoopCounters &c = loop.counters();
	std::string j = "{";
	j += "\"frames_in\":" + std::to_string(c.framesIn.load());
	j += ",\"frames_out\":" + std::to_string(c.framesOut.load());
	j += ",\"frames_dropped\":" + std::to_string(c.dropped.load());
	j += ",\"source_errors\":" + std::to_string(c.sourceErrors.load());
	j += ",\"source_timeouts\":" + std::to_string(c.sourceTimeouts.load());
	j += ",\"sink_errors\":" + std::to_string(c.sinkErrors.load());
	j += ",\"fps\":" + number(loop.fps());
	j += ",\"max_age_frames\":" + std::to_string(c.maxAgeFrames.load());
	j += ",\"latency\":" + timing(loop.latencies());
	j += ",\"stages\":{\"capture\":" + timing(loop.captureTimes());
	const Pipeline &p = loop.pipeline();
	for (std::size_t i = 0; i < p.stageCount(); ++i)
		j += ",\"" + std::string(p.stageName(i)) + "\":" + timing(p.stageTimes(i), &p.stage(i));
	j += ",\"output\":" + timing(loop.outputTimes()) + "}";
	j += "}";
	return j;
}

} // namespace moodcam
