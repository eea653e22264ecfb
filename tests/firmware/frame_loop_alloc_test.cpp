// Zero heap allocations per frame in steady state: every operator new in the process is counted
// while the loop moves frames 100..1300 through a stage, from a fake camera to a sink.
#include "firmware/fitted_source.hpp"
#include "firmware/frame_loop.hpp"

#include "platform/api/clock.hpp"
#include "platform/fake/fake_camera.hpp"

#include "tests/support/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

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

// Runs camera through the loop past the measured frames; the allocations made during them.
long allocationsWhileRunning(CameraSource &camera, Clock &clock, bool live, std::int64_t &writes)
{
	EXPECT_TRUE(camera.open().isOk());
	CountingSink sink;
	Pipeline pipeline;
	EXPECT_TRUE(pipeline.addStage(std::make_unique<InvertStage>()).isOk());
	EXPECT_TRUE(pipeline.configure({}).isOk());
	FrameLoop loop(camera, pipeline, sink, clock);
	sink.loop = &loop;
	FrameLoopSettings settings;
	settings.dropWhenBehind = live;
	EXPECT_TRUE(loop.configure(settings).isOk());
	EXPECT_TRUE(loop.run().isOk());
	writes = sink.writes();
	return sink.allocationsDuringMeasuredFrames();
}

FakeCameraScript fastScript(int width, int height, bool live)
{
	FakeCameraScript script;
	script.width = width;
	script.height = height;
	script.live = live;
	script.fps = 2000; // live, but fast enough to keep the test short
	script.frames = -1; // the sink stops the loop after the measured frames
	return script;
}

} // namespace

TEST(FrameLoopAllocations, NonePerFrameAfterWarmUp)
{
	for (bool live : { false, true }) {
		SteadyClock clock;
		FakeCamera camera(fastScript(160, 120, live), &clock);
		std::int64_t writes = 0;
		EXPECT_EQ(allocationsWhileRunning(camera, clock, live, writes), 0) << "live=" << live;
		ASSERT_GT(writes, kWarmUp + kMeasured) << "live=" << live;
	}
}

TEST(FrameLoopAllocations, ACameraOfAnotherSizeAddsOnlyOpenCvsScaling)
{
	// A 2:1 camera cropped to the loop's 4:3. cv::resize builds its tables on every call, and that
	// is all the fitting may allocate: the frames it scales through are kept.
	cv::setNumThreads(0); // the same count of allocations per call on any machine
	const cv::Mat camera(100, 200, CV_8UC3, cv::Scalar::all(7));
	cv::Mat scaled(120, 160, CV_8UC3);
	const long before = test::allocationCount();
	for (int i = 0; i < 10; ++i)
		cv::resize(camera(cv::Rect(33, 0, 133, 100)), scaled, scaled.size(), 0, 0, cv::INTER_AREA);
	const long perResize = (test::allocationCount() - before) / 10;

	SteadyClock clock;
	FittedSource fitted(std::make_unique<FakeCamera>(fastScript(200, 100, false), &clock), 160, 120, FrameFit::Crop);
	std::int64_t writes = 0;
	const long allocations = allocationsWhileRunning(fitted, clock, false, writes);
	ASSERT_GT(writes, kWarmUp + kMeasured);
	EXPECT_TRUE(fitted.fitting());
	EXPECT_LE(allocations, perResize * (kMeasured + 4)) << perResize << " per cv::resize";
	cv::setNumThreads(-1);
}

TEST(FrameLoopAllocations, TheCounterSeesAllocations)
{
	const long before = test::allocationCount();
	auto p = std::make_unique<int>(3);
	EXPECT_EQ(test::allocationCount() - before, 1);
}
