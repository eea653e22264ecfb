// ServiceMonitor with a recording notifier and log: READY once, watchdog pings at half the
// interval while frames come, a STATUS line a second, a health record per interval.
#include "firmware/service_monitor.hpp"
#include "platform/fake/fake_camera.hpp"
#include "platform/fake/manual_clock.hpp"
#include "platform/fake/recording_notifier.hpp"
#include "platform/fake/recording_sink.hpp"

#include <gtest/gtest.h>

namespace moodcam {
namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Rig {
	ManualClock clock;
	FakeCamera camera { FakeCameraScript {}, nullptr };
	Pipeline pipeline;
	NullSink sink;
	FrameLoop loop { camera, pipeline, sink, clock };
	RecordingNotifier notifier { 1000 * kMs };
	RecordingHealthLog log;
	Controls controls;
	ServiceMonitor monitor { notifier, log, loop, controls, { 10.0, 1.0 } };
	Frame frame;

	// n frames at 30 FPS from t0, each 5 ms old when it reaches the monitor.
	std::int64_t feed(int n, std::int64_t t0, bool face = true)
	{
		std::int64_t t = t0;
		for (int i = 0; i < n; ++i) {
			t = t0 + static_cast<std::int64_t>(i) * 33'333'333;
			frame.captureNs = t - 5 * kMs;
			FrameContext ctx;
			ctx.frame = &frame;
			ctx.face.found = face;
			monitor.onFrame(ctx, t);
		}
		return t;
	}
};

TEST(ServiceMonitor, ReadyOnceThenWatchdogAtHalfTheInterval)
{
	Rig r;
	EXPECT_EQ(r.notifier.count("READY=1"), 0); // nothing before the first frame
	r.feed(90, 0); // 3 s of frames
	EXPECT_EQ(r.notifier.count("READY=1"), 1);
	// One ping with READY, then one whenever 500 ms have passed since the last: 0.53, 1.03, 1.57,
	// 2.10 and 2.63 s (2.97 s is the last frame).
	EXPECT_EQ(r.notifier.count("WATCHDOG=1"), 6);
	EXPECT_EQ(r.notifier.messages().front(), "READY=1");
	ASSERT_FALSE(r.log.events().empty());
	EXPECT_EQ(r.log.events().front().first, ServiceEvent::Ready);
}

TEST(ServiceMonitor, NoWatchdogWithoutAnInterval)
{
	Rig r;
	RecordingNotifier quiet(0);
	ServiceMonitor m(quiet, r.log, r.loop, r.controls, { 10.0, 1.0 });
	FrameContext ctx;
	ctx.frame = &r.frame;
	for (int i = 0; i < 60; ++i)
		m.onFrame(ctx, i * 33'333'333);
	EXPECT_EQ(quiet.count("READY=1"), 1);
	EXPECT_EQ(quiet.count("WATCHDOG=1"), 0);
}

TEST(ServiceMonitor, StatusLineEachSecondWithFpsExpressionAndFace)
{
	Rig r;
	r.controls.target = Expression::Happy;
	r.feed(32, 0); // the 32nd frame is the first past one second
	ASSERT_EQ(r.notifier.count("STATUS="), 1);
	std::string status;
	for (const auto &m : r.notifier.messages())
		if (m.rfind("STATUS=", 0) == 0)
			status = m;
	EXPECT_EQ(status, "STATUS=30.0 fps, expression happy, face tracked");
	r.controls.passthrough = true;
	r.feed(35, 1'066 * kMs, false);
	std::string last;
	for (const auto &m : r.notifier.messages())
		if (m.rfind("STATUS=", 0) == 0)
			last = m;
	EXPECT_EQ(r.notifier.count("STATUS="), 2);
	EXPECT_EQ(last, "STATUS=30.0 fps, expression happy (passthrough), no face");
}

TEST(ServiceMonitor, HealthRecordPerIntervalWithRatesAndStages)
{
	Rig r;
	r.controls.target = Expression::Sad;
	std::int64_t t = r.feed(302, 0); // the 302nd frame is the first past 10 s
	ASSERT_EQ(r.log.records().size(), 1u);
	const HealthRecord h = r.log.records()[0];
	EXPECT_NEAR(h.fps, 30.0, 0.01);
	EXPECT_EQ(h.frames, 301);
	EXPECT_NEAR(h.latencyMs, 5.0, 1e-6);
	EXPECT_DOUBLE_EQ(h.tracking, 1.0);
	EXPECT_STREQ(h.expression, "sad");
	EXPECT_TRUE(h.cameraOk);
	EXPECT_EQ(h.stageCount, 0);
	// Half the next interval without a face.
	t = r.feed(150, t + 33'333'333, true);
	r.feed(151, t + 33'333'333, false);
	ASSERT_EQ(r.log.records().size(), 2u);
	EXPECT_NEAR(r.log.records()[1].tracking, 150.0 / 301.0, 0.01);
}

} // namespace
} // namespace moodcam
