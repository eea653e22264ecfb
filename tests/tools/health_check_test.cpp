// moodcam-health's verdicts on recorded logs: healthy, low FPS, camera lost, watchdog, restarts,
// nothing logged; and the binary's exit codes and one-line output.
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"
#include "tools/health/health_check.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace moodcam {
namespace {

const std::string kData = MOODCAM_SOURCE_DIR "/tests/tools/data/";
constexpr double kNow = 1765594800.0; // the recorded logs end just before this
constexpr double kWindow = 300.0;

std::string read(const std::string &name)
{
	std::ifstream f(kData + name);
	return { std::istreambuf_iterator<char>(f), {} };
}

HealthVerdict judge(const std::string &name, double minFps = 20.0) { return judgeHealth(parseLogText(read(name)), kNow, kWindow, minFps); }

TEST(HealthCheck, HealthyLog)
{
	const HealthVerdict v = judge("healthy.log");
	EXPECT_TRUE(v.healthy) << v.reason;
	EXPECT_EQ(v.records, 30);
	EXPECT_EQ(v.reason, "ok: 30 health records in the last 5 min, FPS 29.8 to 30.0");
}

TEST(HealthCheck, LowFpsNamesTheValueAndTime)
{
	const HealthVerdict v = judge("low_fps.log");
	EXPECT_FALSE(v.healthy);
	EXPECT_EQ(v.reason, "FPS fell to 12.4 at 2025-12-13 02:58:15 UTC (minimum 20.0)");
	EXPECT_TRUE(judge("low_fps.log", 10.0).healthy); // a lower minimum passes it
}

TEST(HealthCheck, CameraLost)
{
	const HealthVerdict v = judge("camera_lost.log");
	EXPECT_FALSE(v.healthy);
	EXPECT_EQ(v.reason, "camera lost at 2025-12-13 02:57:00 UTC (it came back)");
}

TEST(HealthCheck, WatchdogAndRestartFromSystemdLines)
{
	const HealthVerdict w = judge("watchdog.log");
	EXPECT_FALSE(w.healthy);
	EXPECT_EQ(w.reason.rfind("watchdog fired at 2025-12-13 02:58:00 UTC", 0), 0u) << w.reason;
	const HealthVerdict r = judge("restarted.log");
	EXPECT_FALSE(r.healthy);
	EXPECT_EQ(r.reason, "service restarted 1 time(s) in the last 5 min");
}

TEST(HealthCheck, OldOrMissingRecordsAreNotHealth)
{
	// The healthy log judged an hour later: nothing in the window.
	const HealthVerdict v = judgeHealth(parseLogText(read("healthy.log")), kNow + 3600, kWindow, 20.0);
	EXPECT_FALSE(v.healthy);
	EXPECT_EQ(v.reason, "no health record in the last 5 min (is moodcam running?)");
	EXPECT_FALSE(judgeHealth({}, kNow, kWindow, 20.0).healthy);
}

TEST(HealthCheck, BinaryExitCodesAndOutput)
{
	const std::string bin = test::binPath("moodcam-health"), now = std::to_string(kNow);
	const test::ProcessResult ok = test::runProcess({ bin, "--log", kData + "healthy.log", "--now", now });
	EXPECT_EQ(ok.exitCode, 0) << ok.err;
	EXPECT_EQ(ok.out, "ok: 30 health records in the last 5 min, FPS 29.8 to 30.0\n");
	const test::ProcessResult low = test::runProcess({ bin, "--log", kData + "low_fps.log", "--now", now });
	EXPECT_EQ(low.exitCode, 1);
	EXPECT_EQ(low.out.rfind("unhealthy: FPS fell to 12.4", 0), 0u) << low.out;
	const test::ProcessResult cfg = test::runProcess(
		{ bin, "--log", kData + "low_fps.log", "--now", now, "--config", MOODCAM_SOURCE_DIR "/config/moodcam.toml" });
	EXPECT_EQ(cfg.exitCode, 1); // log.min_fps = 20 there
	const test::ProcessResult missing = test::runProcess({ bin, "--log", "/nonexistent.log" });
	EXPECT_EQ(missing.exitCode, 2);
	EXPECT_NE(missing.err.find("cannot read the log '/nonexistent.log'"), std::string::npos);
	EXPECT_EQ(test::runProcess({ bin, "--minutes", "-3", "--log", kData + "healthy.log" }).exitCode, 2);
}

} // namespace
} // namespace moodcam
