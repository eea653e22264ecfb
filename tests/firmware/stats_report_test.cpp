// The --stats object carries the loop's real counts and one entry per stage.
#include "firmware/stats_report.hpp"

#include "platform/api/clock.hpp"
#include "platform/fake/fake_camera.hpp"
#include "platform/fake/recording_sink.hpp"

#include <gtest/gtest.h>

using namespace moodcam;

namespace {
class NamedStage final : public Stage
{
public:
	const char *name() const noexcept override { return "landmarks"; }
	Status configure(const PipelineSettings &) override { return Status::ok(); }
	void process(FrameContext &) noexcept override {}
};
} // namespace

TEST(StatsReport, ReportsCountsAndStages)
{
	SteadyClock clock;
	FakeCameraScript script;
	script.width = 32;
	script.height = 16;
	script.live = false;
	script.frames = 25;
	FakeCamera cam(script, nullptr);
	ASSERT_TRUE(cam.open().isOk());
	RecordingSink sink;
	ASSERT_TRUE(sink.open({ 32, 16, 30 }).isOk());
	Pipeline pipeline;
	ASSERT_TRUE(pipeline.addStage(std::make_unique<NamedStage>()).isOk());
	FrameLoop loop(cam, pipeline, sink, clock);
	ASSERT_TRUE(loop.configure({}).isOk());
	ASSERT_TRUE(loop.run().isOk());
	const std::string json = statsJson(loop);
	EXPECT_NE(json.find("\"frames_in\":25,"), std::string::npos) << json;
	EXPECT_NE(json.find("\"frames_out\":25,"), std::string::npos) << json;
	EXPECT_NE(json.find("\"frames_dropped\":0,"), std::string::npos) << json;
	EXPECT_NE(json.find("\"landmarks\":{\"count\":25,"), std::string::npos) << json;
	EXPECT_NE(json.find("\"capture\":{\"count\":25,"), std::string::npos) << json;
	EXPECT_NE(json.find("\"output\":{\"count\":25,"), std::string::npos) << json;
	EXPECT_EQ(json.front(), '{');
	EXPECT_EQ(json.back(), '}');
}
