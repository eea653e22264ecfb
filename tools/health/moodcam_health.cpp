// moodcam-health: reads the last N minutes of moodcam's journal (or a log file) and exits non-zero
// with a one-line reason when the box was unhealthy; the systemd timer logs its verdict.
#include "firmware/config.hpp"
#include "tools/health/health_check.hpp"

#if MOODCAM_HAVE_SYSTEMD
#include <systemd/sd-journal.h>
#endif

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

using namespace moodcam;

namespace {

int usage(FILE *to)
{
	std::fprintf(to, "usage: moodcam-health [--log FILE] [--minutes N] [--min-fps X] [--config FILE] [--now EPOCH_S]\n"
			 "Judges the last N minutes (default 5) of moodcam's journal, or of a log file with --log.\n"
			 "Exit 0 healthy, 1 unhealthy (the reason is the one output line), 2 usage or read error.\n"
			 "--min-fps defaults to log.min_fps of --config (else 20).\n");
	return to == stdout ? 0 : 2;
}

int fail(const std::string &message)
{
	std::fprintf(stderr, "moodcam-health: error: %s\n", message.c_str());
	return 2;
}

bool parseNumber(const std::string &s, double &out)
{
	char *end = nullptr;
	out = std::strtod(s.c_str(), &end);
	return !s.empty() && end && *end == '\0';
}

#if MOODCAM_HAVE_SYSTEMD
// Our records and systemd's lines about the unit, as text lines with their journal time.
bool readJournal(double sinceS, std::vector<LogLine> &lines, std::string &error)
{
	sd_journal *j = nullptr;
	if (int r = sd_journal_open(&j, SD_JOURNAL_LOCAL_ONLY); r < 0) {
		error = std::string("cannot open the journal: ") + std::strerror(-r);
		return false;
	}
	sd_journal_add_match(j, "SYSLOG_IDENTIFIER=moodcam", 0);
	sd_journal_add_disjunction(j);
	sd_journal_add_match(j, "UNIT=moodcam.service", 0);
	sd_journal_seek_realtime_usec(j, static_cast<std::uint64_t>(sinceS * 1e6));
	while (sd_journal_next(j) > 0) {
		std::uint64_t usec = 0;
		const void *data = nullptr;
		std::size_t len = 0;
		if (sd_journal_get_realtime_usec(j, &usec) < 0 || sd_journal_get_data(j, "MESSAGE", &data, &len) < 0)
			continue;
		std::string text(static_cast<const char *>(data) + 8, len - 8); // after "MESSAGE="
		lines.push_back({ static_cast<double>(usec) * 1e-6, text });
	}
	sd_journal_close(j);
	return true;
}
#endif

} // namespace

int main(int argc, char **argv)
{
	std::string logPath, configPath;
	double minutes = 5.0, minFps = -1.0;
	double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
	for (int i = 1; i < argc; ++i) {
		const std::string k = argv[i];
		if (k == "--help" || k == "-h")
			return usage(stdout);
		if (i + 1 >= argc)
			return k.rfind("--", 0) == 0 ? fail(k + " needs a value") : usage(stderr);
		const std::string v = argv[++i];
		if (k == "--log")
			logPath = v;
		else if (k == "--config")
			configPath = v;
		else if (k == "--minutes") {
			if (!parseNumber(v, minutes) || minutes <= 0)
				return fail("--minutes '" + v + "': expected a number > 0");
		} else if (k == "--min-fps") {
			if (!parseNumber(v, minFps) || minFps < 0)
				return fail("--min-fps '" + v + "': expected a number >= 0");
		} else if (k == "--now") {
			if (!parseNumber(v, now))
				return fail("--now '" + v + "': expected seconds since the epoch");
		} else
			return fail("unknown option '" + k + "' (see --help)");
	}
	if (minFps < 0) {
		minFps = 20.0;
		if (!configPath.empty()) {
			auto cfg = loadConfigFile(configPath);
			if (!cfg)
				return fail(cfg.status().message());
			minFps = cfg->log.minFps;
		}
	}

	std::vector<LogLine> lines;
	if (!logPath.empty()) {
		std::ifstream f(logPath);
		if (!f)
			return fail("cannot read the log '" + logPath + "'");
		std::stringstream text;
		text << f.rdbuf();
		lines = parseLogText(text.str());
	} else {
#if MOODCAM_HAVE_SYSTEMD
		std::string error;
		if (!readJournal(now - minutes * 60.0, lines, error))
			return fail(error);
#else
		return fail("built without libsystemd: pass --log FILE");
#endif
	}
	const HealthVerdict v = judgeHealth(lines, now, minutes * 60.0, minFps);
	std::printf("%s%s\n", v.healthy ? "" : "unhealthy: ", v.reason.c_str());
	return v.healthy ? 0 : 1;
}
