// Journal records: MESSAGE carries the same text as the stderr line, the fields carry the numbers.
#include "platform/systemd/journal_health_log.hpp"

#include "platform/system/health_text.hpp"

#include <syslog.h>
#include <systemd/sd-journal.h>

#include <sys/uio.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

namespace moodcam {

namespace {

class JournalHealthLog final : public HealthLog
{
public:
	void record(const HealthRecord &r) noexcept override
	{
		// Fixed buffers and sd_journal_sendv: one field per stage, nothing allocated here.
		constexpr int kFields = 11 + kMaxHealthStages;
		char fields[kFields][160];
		iovec iov[kFields];
		int n = 0;
		auto add = [&](const char *format, auto... args) {
			const int len = std::snprintf(fields[n], sizeof fields[n], format, args...);
			iov[n] = { fields[n], static_cast<std::size_t>(std::min<int>(len, sizeof fields[n] - 1)) };
			++n;
		};
		char message[1024];
		formatHealthText(r, message, sizeof message);
		add("MESSAGE=%s", message);
		add("PRIORITY=%d", LOG_INFO);
		add("SYSLOG_IDENTIFIER=%s", "moodcam");
		add("MOODCAM_RECORD=%s", "health");
		add("MOODCAM_FPS=%.2f", r.fps);
		add("MOODCAM_LATENCY_MS=%.2f", r.latencyMs);
		add("MOODCAM_DROPPED=%lld", static_cast<long long>(r.dropped));
		add("MOODCAM_TRACKING=%.3f", r.tracking);
		add("MOODCAM_EXPRESSION=%s", r.expression);
		add("MOODCAM_CAMERA=%s", r.cameraOk ? "ok" : "lost");
		add("MOODCAM_FRAMES=%lld", static_cast<long long>(r.frames));
		for (int i = 0; i < r.stageCount && i < kMaxHealthStages; ++i) {
			char name[32];
			int k = 0;
			for (const char *c = r.stageNames[i]; *c && k < 31; ++c)
				name[k++] = static_cast<char>(std::toupper(static_cast<unsigned char>(*c)));
			name[k] = '\0';
			add("MOODCAM_STAGE_%s_MS=%.3f", name, r.stageMs[i]);
		}
		sd_journal_sendv(iov, n);
	}

	void event(ServiceEvent e, const char *detail) noexcept override
	{
		char message[512];
		formatEventText(e, detail, message, sizeof message);
		const bool bad = e == ServiceEvent::CameraLost;
		sd_journal_send("MESSAGE=%s", message, "PRIORITY=%d", bad ? LOG_WARNING : LOG_NOTICE, "SYSLOG_IDENTIFIER=moodcam",
				"MOODCAM_RECORD=event", "MOODCAM_EVENT=%s", serviceEventName(e), nullptr);
	}
};

} // namespace

std::unique_ptr<HealthLog> makeJournalHealthLog()
{
	std::error_code ec;
	if (!std::filesystem::exists("/run/systemd/journal/socket", ec))
		return nullptr;
	return std::make_unique<JournalHealthLog>();
}

} // namespace moodcam
