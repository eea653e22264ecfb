// Pipeline: stages run in order, are timed, and a failing configure names the stage.
#include "core/pipeline/pipeline.hpp"

#include "platform/fake/manual_clock.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace moodcam;

namespace {

class RecordingStage final : public Stage
{
public:
	RecordingStage(const char *name, std::vector<std::string> &log, ManualClock &clock, std::int64_t costNs, bool failConfigure = false)
		: name_(name), log_(log), clock_(clock), costNs_(costNs), failConfigure_(failConfigure)
	{}
	const char *name() const noexcept override { return name_; }
	Status configure(const PipelineSettings &settings) override
	{
		if (failConfigure_)
			return invalidArgument("model file missing");
		width_ = settings.width;
		return Status::ok();
	}
	void process(FrameContext &ctx) noexcept override
	{
		log_.push_back(name_);
		clock_.advanceNs(costNs_);
		ctx.effectApplied = width_ > 0;
	}

private:
	const char *name_;
	std::vector<std::string> &log_;
	ManualClock &clock_;
	std::int64_t costNs_;
	bool failConfigure_;
	int width_ = 0;
};

} // namespace

TEST(Pipeline, RunsStagesInOrderAndTimesEach)
{
	ManualClock clock;
	std::vector<std::string> log;
	Pipeline p;
	ASSERT_TRUE(p.addStage(std::make_unique<RecordingStage>("detect", log, clock, 2'000'000)).isOk());
	ASSERT_TRUE(p.addStage(std::make_unique<RecordingStage>("landmarks", log, clock, 500'000)).isOk());
	PipelineSettings settings;
	settings.width = 64;
	ASSERT_TRUE(p.configure(settings).isOk());
	FrameContext ctx;
	p.process(ctx, clock);
	p.process(ctx, clock);
	EXPECT_EQ(log, (std::vector<std::string> { "detect", "landmarks", "detect", "landmarks" }));
	EXPECT_TRUE(ctx.effectApplied);
	ASSERT_EQ(p.stageCount(), 2u);
	EXPECT_STREQ(p.stageName(1), "landmarks");
	EXPECT_DOUBLE_EQ(p.stageTimes(0).summarize().medianMs, 2.0);
	EXPECT_DOUBLE_EQ(p.stageTimes(1).summarize().medianMs, 0.5);
}

TEST(Pipeline, ConfigureFailureNamesTheStage)
{
	ManualClock clock;
	std::vector<std::string> log;
	Pipeline p;
	ASSERT_TRUE(p.addStage(std::make_unique<RecordingStage>("detect", log, clock, 0)).isOk());
	ASSERT_TRUE(p.addStage(std::make_unique<RecordingStage>("fit", log, clock, 0, true)).isOk());
	const Status s = p.configure({});
	ASSERT_FALSE(s.isOk());
	EXPECT_EQ(s.message(), "stage 'fit': model file missing");
}

TEST(Pipeline, RefusesMoreThanItsCapacity)
{
	ManualClock clock;
	std::vector<std::string> log;
	Pipeline p;
	for (std::size_t i = 0; i < Pipeline::kMaxStages; ++i)
		ASSERT_TRUE(p.addStage(std::make_unique<RecordingStage>("s", log, clock, 0)).isOk());
	EXPECT_FALSE(p.addStage(std::make_unique<RecordingStage>("extra", log, clock, 0)).isOk());
}
