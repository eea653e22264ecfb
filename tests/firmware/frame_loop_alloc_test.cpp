// Zero heap allocations per frame in steady state: every operator new in the process is counted
// while the loop moves frames 100..1300 through a stage, from a fake camera to a sink.
#include "firmware/frame_loop.hpp"

#include "platform/api/clock.hpp"
#include "platform/fake/fake_camera.hpp"

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

using namespace moodcam;

namespace {

constexpr std::int64_t kWarmUp = 100;
constexpr std::int64_t kMeasured = 1200;

// Snapshots the allocation counter when the warm-up ends and when the measured frames are done,
// then stops the loop: the test does not depend on how many frames a live run drops.
class CountingSink final : public VideoSink
{
public:
	FrameLoop *loop = nullptr;
	Status open(const SinkFormat &) override { return Status::ok(); }
	bool write(const ImageView &frame) noexcept override
	{
		checksum_ += frame.planes[0][0];
		if (writes_ == kWarmUp)
			atWarm_ = test::allocationCount();
		if (writes_ == kWarmUp + kMeasured) {
			atEnd_ = test::allocationCount();
			loop->requestStop();
		}
		++writes_;
		return true;
	}
	const char *lastError() const noexcept override { return ""; }
	Status close() override { return Status::ok(); }
	std::string description() const override { return "counting sink"; }

	long allocationsDuringMeasuredFrames() const { return atEnd_ - atWarm_; }
	std::int64_t writes() const { return writes_; }

private:
	std::int64_t writes_ = 0;
	long atWarm_ = -1, atEnd_ = -1;
	unsigned checksum_ = 0;
};

// A stage that touches every pixel, as real stages will.
class InvertStage final : public Stage
{
public:
	const char *name() const noexcept override { return "invert"; }
	Status configure(const PipelineSettings &) override { return Status::ok(); }
	void process(FrameContext &ctx) noexcept override
	{
		ImageView &v = ctx.frame->image;
		for (int y = 0; y < v.height; ++y)
			for (std::size_t x = 0; x < v.strides[0]; ++x)
				v.row(0, y)[x] = static_cast<std::uint8_t>(255 - v.row(0, y)[x]);
	}
};

} // namespace

TEST(FrameLoopAllocations, NonePerFrameAfterWarmUp)
{
	for (bool live : { false, true }) {
		SteadyClock clock;
		FakeCameraScript script;
		script.width = 160;
		script.height = 120;
		script.live = live;
		script.fps = 2000; // live, but fast enough to keep the test short
		script.frames = -1; // the sink stops the loop after the measured frames
		FakeCamera camera(script, &clock);
		ASSERT_TRUE(camera.open().isOk());
		CountingSink sink;
		Pipeline pipeline;
		ASSERT_TRUE(pipeline.addStage(std::make_unique<InvertStage>()).isOk());
		ASSERT_TRUE(pipeline.configure({}).isOk());
		FrameLoop loop(camera, pipeline, sink, clock);
		sink.loop = &loop;
		FrameLoopSettings settings;
		settings.dropWhenBehind = live;
		ASSERT_TRUE(loop.configure(settings).isOk());
		ASSERT_TRUE(loop.run().isOk());
		ASSERT_GT(sink.writes(), kWarmUp + kMeasured) << "live=" << live;
		EXPECT_EQ(sink.allocationsDuringMeasuredFrames(), 0) << "live=" << live;
	}
}

TEST(FrameLoopAllocations, TheCounterSeesAllocations)
{
	const long before = test::allocationCount();
	auto p = std::make_unique<int>(3);
	EXPECT_EQ(test::allocationCount() - before, 1);
}
