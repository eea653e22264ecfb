// Frame loop: order and completeness for files, bounded latency with drops for live sources,
// clean stops and failures that name their cause.
#include "firmware/frame_loop.hpp"

#include "core/base/owned_image.hpp"
#include "platform/api/clock.hpp"
#include "platform/fake/fake_camera.hpp"
#include "platform/fake/recording_sink.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include <thread>

using namespace moodcam;

namespace {

// Deliberately slow: stands in for a stage that misses its budget.
class SlowStage final : public Stage
{
public:
	explicit SlowStage(std::chrono::milliseconds cost) : cost_(cost) {}
	const char *name() const noexcept override { return "slow"; }
	Status configure(const PipelineSettings &) override { return Status::ok(); }
	void process(FrameContext &) noexcept override { std::this_thread::sleep_for(cost_); }

private:
	std::chrono::milliseconds cost_;
};

FakeCameraScript smallCamera(bool live, std::int64_t frames)
{
	FakeCameraScript s;
	s.width = 64;
	s.height = 32;
	s.live = live;
	s.frames = frames;
	s.fps = 100;
	return s;
}

struct Rig {
	Rig(FakeCameraScript script, std::int64_t failAtWrite = -1) : camera(std::move(script), &clock), sink(4096, failAtWrite)
	{
		EXPECT_TRUE(camera.open().isOk());
		EXPECT_TRUE(sink.open({ 64, 32, 100 }).isOk());
	}
	SteadyClock clock;
	FakeCamera camera;
	RecordingSink sink;
	Pipeline pipeline;
};

} // namespace

TEST(FrameLoop, FileLikeSourceDeliversEveryFrameInOrder)
{
	Rig rig(smallCamera(false, 500));
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	ASSERT_TRUE(loop.run().isOk());
	ASSERT_EQ(rig.sink.frames().size(), 500u);
	for (std::size_t i = 0; i < 500; ++i)
		ASSERT_EQ(rig.sink.frames()[i].stamp, i);
	EXPECT_EQ(loop.counters().framesIn.load(), 500);
	EXPECT_EQ(loop.counters().framesOut.load(), 500);
	EXPECT_EQ(loop.counters().dropped.load(), 0);
	EXPECT_GT(loop.fps(), 0.0);
}

TEST(FrameLoop, SlowStageOnALiveSourceDropsFramesAndKeepsLatencyBounded)
{
	// 100 fps camera, a 25 ms stage: 3 of every 4 frames cannot be processed.
	auto runWith = [](bool drop, std::int64_t &dropped, std::int64_t &maxAge, double &p99Ms, std::int64_t &out) {
		Rig rig(smallCamera(true, -1));
		ASSERT_TRUE(rig.pipeline.addStage(std::make_unique<SlowStage>(std::chrono::milliseconds(25))).isOk());
		FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
		FrameLoopSettings settings;
		settings.dropWhenBehind = drop;
		settings.maxFrames = 80;
		ASSERT_TRUE(loop.configure(settings).isOk());
		ASSERT_TRUE(loop.run().isOk());
		const auto &c = loop.counters();
		EXPECT_EQ(c.framesIn.load(), c.framesOut.load() + c.dropped.load()) << "every frame is written or counted as dropped";
		dropped = c.dropped.load();
		maxAge = c.maxAgeFrames.load();
		p99Ms = loop.latencies().summarize().p99Ms;
		out = c.framesOut.load();
	};
	std::int64_t dropped = 0, maxAge = 0, out = 0;
	double p99 = 0;
	runWith(true, dropped, maxAge, p99, out);
	EXPECT_GT(dropped, 30);
	EXPECT_GT(out, 5);
	// Depth 2 on each side: a written frame is never older than the frames in flight (pool of
	// 2 * 2 + 3). That holds for both policies; what the drop policy changes is the time below.
	EXPECT_LE(maxAge, 2 * 2 + 3);
	EXPECT_LT(p99, 250.0);

	// Without the drop policy the same run queues up: every frame is kept, and latency grows.
	std::int64_t keptDropped = 0, keptAge = 0, keptOut = 0;
	double keptP99 = 0;
	runWith(false, keptDropped, keptAge, keptP99, keptOut);
	EXPECT_EQ(keptDropped, 0);
	EXPECT_EQ(keptOut, 80);
	EXPECT_GT(keptP99, 2 * p99);
}

TEST(FrameLoop, RequestStopEndsAnEndlessRunWithoutLosingQueuedFrames)
{
	Rig rig(smallCamera(false, -1));
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	std::thread stopper([&] {
		std::this_thread::sleep_for(std::chrono::milliseconds(100));
		loop.requestStop();
	});
	ASSERT_TRUE(loop.run().isOk());
	stopper.join();
	EXPECT_GT(loop.counters().framesOut.load(), 0);
	EXPECT_EQ(loop.counters().framesIn.load(), loop.counters().framesOut.load());
	EXPECT_EQ(loop.counters().dropped.load(), 0);
}

TEST(FrameLoop, SinkFailureStopsAFileRunWithTheSinksMessage)
{
	Rig rig(smallCamera(false, 200), 10);
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	const Status s = loop.run();
	ASSERT_FALSE(s.isOk());
	EXPECT_NE(s.message().find("scripted failure at write 10"), std::string::npos) << s.message();
	EXPECT_LT(loop.counters().framesIn.load(), 200);
}

TEST(FrameLoop, SourceErrorStopsAFileRunButNotALiveOne)
{
	{
		FakeCameraScript script = smallCamera(false, 50);
		script.faults = { { 7, ReadResult::Error } };
		Rig rig(script);
		FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
		ASSERT_TRUE(loop.configure({}).isOk());
		const Status s = loop.run();
		ASSERT_FALSE(s.isOk());
		EXPECT_NE(s.message().find("scripted error at read 7"), std::string::npos);
		EXPECT_EQ(loop.counters().framesOut.load(), 7);
	}
	{
		FakeCameraScript script = smallCamera(true, 30);
		script.fps = 1000;
		script.faults = { { 3, ReadResult::Error }, { 4, ReadResult::Timeout }, { 9, ReadResult::Error } };
		Rig rig(script);
		FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
		FrameLoopSettings settings;
		settings.dropWhenBehind = true;
		ASSERT_TRUE(loop.configure(settings).isOk());
		ASSERT_TRUE(loop.run().isOk());
		EXPECT_EQ(loop.counters().sourceErrors.load(), 2);
		EXPECT_EQ(loop.counters().sourceTimeouts.load(), 1);
		EXPECT_EQ(loop.counters().framesIn.load(), 30);
	}
}

TEST(FrameLoop, LiveSourceThatKeepsFailingEndsTheLoop)
{
	FakeCameraScript script = smallCamera(true, -1);
	script.fps = 1000;
	for (int i = 0; i < 10; ++i)
		script.faults.push_back({ i, ReadResult::Error });
	Rig rig(script);
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	FrameLoopSettings settings;
	settings.dropWhenBehind = true;
	settings.maxConsecutiveSourceErrors = 5;
	ASSERT_TRUE(loop.configure(settings).isOk());
	const Status s = loop.run();
	EXPECT_FALSE(s.isOk());
	EXPECT_EQ(loop.counters().sourceErrors.load(), 5);
}

TEST(FrameLoop, LiveSinkThatKeepsFailingEndsTheLoopButOneFailureDoesNot)
{
	{
		// One failed write of a live run is counted and skipped.
		FakeCameraScript script = smallCamera(true, 20); // 100 fps: the sink keeps up, write 3 fails
		Rig rig(script, 3);
		FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
		FrameLoopSettings settings;
		settings.dropWhenBehind = true;
		ASSERT_TRUE(loop.configure(settings).isOk());
		ASSERT_TRUE(loop.run().isOk());
		EXPECT_EQ(loop.counters().sinkErrors.load(), 1);
	}
	{
		// A sink that never accepts a frame ends an endless live run with its message.
		class BrokenSink final : public VideoSink
		{
		public:
			Status open(const SinkFormat &) override { return Status::ok(); }
			bool write(const ImageView &) noexcept override { return false; }
			const char *lastError() const noexcept override { return "output 'x': disk full"; }
			Status close() override { return Status::ok(); }
			std::string description() const override { return "broken"; }
		} broken;
		FakeCameraScript script = smallCamera(true, -1);
		script.fps = 1000;
		Rig rig(script);
		FrameLoop loop(rig.camera, rig.pipeline, broken, rig.clock);
		FrameLoopSettings settings;
		settings.dropWhenBehind = true;
		settings.maxConsecutiveSinkErrors = 10;
		ASSERT_TRUE(loop.configure(settings).isOk());
		const Status s = loop.run();
		ASSERT_FALSE(s.isOk());
		EXPECT_EQ(s.message(), "output 'x': disk full");
		// Ten in a row end the run; the few frames already queued are still tried.
		EXPECT_GE(loop.counters().sinkErrors.load(), 10);
		EXPECT_LE(loop.counters().sinkErrors.load(), 10 + 2 * 2 + 2);
	}
}

TEST(FrameLoop, ASpellOfFailedWritesIsToldOnceAndSoIsItsEnd)
{
	// Writes 2..4 fail, then the output takes frames again: told at the first failure and at the
	// first write after, not at each.
	class FlakySink final : public VideoSink
	{
	public:
		Status open(const SinkFormat &) override { return Status::ok(); }
		bool write(const ImageView &) noexcept override
		{
			const int n = writes++;
			return n < 2 || n > 4;
		}
		const char *lastError() const noexcept override { return "hdmi on card0: frame dropped"; }
		Status close() override { return Status::ok(); }
		std::string description() const override { return "flaky"; }
		int writes = 0;
	} flaky;
	struct Told {
		std::vector<std::string> lines;
	} told;
	FakeCameraScript script = smallCamera(true, 20); // 100 fps: the sink keeps up
	Rig rig(script);
	FrameLoop loop(rig.camera, rig.pipeline, flaky, rig.clock);
	FrameLoopSettings settings;
	settings.dropWhenBehind = true; // a live run goes on through single failures
	settings.sinkTrouble = [](void *context, const char *error) noexcept {
		static_cast<Told *>(context)->lines.emplace_back(error != nullptr ? error : "again");
	};
	settings.sinkTroubleContext = &told;
	ASSERT_TRUE(loop.configure(settings).isOk());
	ASSERT_TRUE(loop.run().isOk());
	ASSERT_GE(flaky.writes, 6);
	EXPECT_EQ(loop.counters().sinkErrors.load(), 3);
	ASSERT_EQ(told.lines.size(), 2u);
	EXPECT_EQ(told.lines[0], "hdmi on card0: frame dropped");
	EXPECT_EQ(told.lines[1], "again");
}

TEST(FrameLoop, StopInterruptsABlockedRead)
{
	// A source whose read() blocks until interrupted, like a camera with no frame coming.
	class StuckCamera final : public CameraSource
	{
	public:
		Status open() override
		{
			info_.width = 32;
			info_.height = 16;
			info_.live = true;
			info_.description = "stuck camera";
			return Status::ok();
		}
		const SourceInfo &info() const noexcept override { return info_; }
		ReadResult read(const ImageView &) noexcept override
		{
			while (!interrupted_.load())
				std::this_thread::sleep_for(std::chrono::milliseconds(1));
			return ReadResult::End;
		}
		const char *lastError() const noexcept override { return ""; }
		void interrupt() noexcept override { interrupted_ = true; }

	private:
		SourceInfo info_;
		std::atomic<bool> interrupted_ { false };
	} stuck;
	ASSERT_TRUE(stuck.open().isOk());
	SteadyClock clock;
	RecordingSink sink;
	Pipeline pipeline;
	FrameLoop loop(stuck, pipeline, sink, clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	std::thread stopper([&] {
		std::this_thread::sleep_for(std::chrono::milliseconds(50));
		loop.requestStop();
	});
	ASSERT_TRUE(loop.run().isOk()); // returns at all: without interrupt() this never ends
	stopper.join();
	EXPECT_EQ(loop.counters().framesIn.load(), 0);
}

TEST(FrameLoop, RefusesOversizedFramesAndASecondRun)
{
	{
		FakeCameraScript script = smallCamera(false, 1);
		script.width = 4100;
		script.height = 16;
		Rig rig(script);
		FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
		const Status s = loop.configure({});
		EXPECT_NE(s.message().find("4100x16 are larger than 4096x4096"), std::string::npos) << s.message();
	}
	Rig rig(smallCamera(false, 3));
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	ASSERT_TRUE(loop.run().isOk());
	EXPECT_FALSE(loop.run().isOk());
}

TEST(FrameLoop, RejectsBadQueueDepth)
{
	Rig rig(smallCamera(false, 1));
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	FrameLoopSettings settings;
	settings.queueDepth = 0;
	EXPECT_FALSE(loop.configure(settings).isOk());
	EXPECT_FALSE(loop.run().isOk());
}

namespace {

// Holds one frame back, as the compositor does: marks the delayed frame (first pixel = 255, 0, 255)
// and checks it is the one captured just before the current.
class DelayingStage final : public Stage
{
public:
	const char *name() const noexcept override { return "delaying"; }
	int delayFrames() const noexcept override { return 1; }
	Status configure(const PipelineSettings &) override { return Status::ok(); }
	void process(FrameContext &ctx) noexcept override
	{
		++calls;
		if (!ctx.delayed)
			return;
		if (ctx.delayed->sequence + 1 != ctx.frame->sequence)
			++outOfOrder;
		std::uint8_t *p = ctx.delayed->image.row(0, ctx.delayed->image.height - 1);
		p[0] = 255, p[1] = 0, p[2] = 255;
		++edited;
	}
	int calls = 0, edited = 0, outOfOrder = 0;
};

} // namespace

TEST(FrameLoop, ADelayingStageEditsThePreviousFrameAndNothingIsLost)
{
	Rig rig(smallCamera(false, 50));
	auto stage = std::make_unique<DelayingStage>();
	DelayingStage *delaying = stage.get();
	ASSERT_TRUE(rig.pipeline.addStage(std::move(stage)).isOk());
	EXPECT_EQ(rig.pipeline.outputDelay(), 1);
	FrameLoop loop(rig.camera, rig.pipeline, rig.sink, rig.clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	ASSERT_TRUE(loop.run().isOk());
	ASSERT_EQ(rig.sink.frames().size(), 50u) << "the frame held back at the end goes out too";
	for (std::size_t i = 0; i < 50; ++i)
		ASSERT_EQ(rig.sink.frames()[i].stamp, i) << "order is kept";
	EXPECT_EQ(delaying->calls, 50);
	EXPECT_EQ(delaying->edited, 49) << "every frame but the last was edited as the delayed one";
	EXPECT_EQ(delaying->outOfOrder, 0);
	// The last frame went out as captured, the others with the mark.
	OwnedImage expected(PixelFormat::Bgr888, 64, 32);
	FakeCamera::drawPattern(expected.view(), 49);
	EXPECT_EQ(rig.sink.frames()[49].checksum, RecordingSink::checksum(expected.view()));
	FakeCamera::drawPattern(expected.view(), 48);
	EXPECT_NE(rig.sink.frames()[48].checksum, RecordingSink::checksum(expected.view()));
}

TEST(FrameLoop, SideBySideWritesTheCapturedFrameLeftAndTheEditedOneRight)
{
	SteadyClock clock;
	FakeCamera camera(smallCamera(false, 5), &clock);
	ASSERT_TRUE(camera.open().isOk());
	RecordingSink sink;
	ASSERT_TRUE(sink.open({ 128, 32, 100 }).isOk());
	Pipeline pipeline;
	ASSERT_TRUE(pipeline.addStage(std::make_unique<DelayingStage>()).isOk());
	FrameLoop loop(camera, pipeline, sink, clock);
	FrameLoopSettings settings;
	settings.sideBySide = true;
	ASSERT_TRUE(loop.configure(settings).isOk());
	ASSERT_TRUE(loop.run().isOk());
	ASSERT_EQ(sink.frames().size(), 5u);
	// Rebuild frame 2 as the sink must have seen it: pattern 2 on the left; on the right pattern 2 with the mark.
	OwnedImage both(PixelFormat::Bgr888, 128, 32), half(PixelFormat::Bgr888, 64, 32);
	FakeCamera::drawPattern(half.view(), 2);
	ImageView left = both.view(), right = both.view();
	left.width = right.width = 64;
	right.planes[0] += 3 * 64;
	copyImage(half.view(), left);
	copyImage(half.view(), right);
	std::uint8_t *p = right.row(0, 31);
	p[0] = 255, p[1] = 0, p[2] = 255;
	EXPECT_EQ(sink.frames()[2].checksum, RecordingSink::checksum(both.view()));
}
