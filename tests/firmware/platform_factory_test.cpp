// The factory picks the back end from the shape of the input and output strings.
#include "firmware/platform_factory.hpp"
#include "firmware/resilient_source.hpp"

#include "platform/api/clock.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

using namespace moodcam;

TEST(PlatformFactory, ChoosesSinksByName)
{
	moodcam::test::TempDir dir;
	OutputConfig out;
	out.sink = "null";
	auto null = makeSink(out);
	ASSERT_TRUE(null.isOk());
	EXPECT_EQ(null.value()->description(), "null sink");
	out.sink = dir / "v.mp4";
	EXPECT_NE(makeSink(out).value()->description().find("video"), std::string::npos);
	out.sink = dir.path();
	EXPECT_NE(makeSink(out).value()->description().find("PNG sequence"), std::string::npos);
	out.sink = dir / "f_%04d.png";
	EXPECT_NE(makeSink(out).value()->description().find("f_%04d.png"), std::string::npos);
	out.sink = dir / "out.xyz";
	EXPECT_NE(makeSink(out).status().message().find("unknown kind of output"), std::string::npos);
}

TEST(PlatformFactory, TestPatternSourceUsesTheConfiguredSize)
{
	SteadyClock clock;
	InputConfig in;
	in.source = "test-pattern";
	in.width = 320;
	in.height = 240;
	in.frames = 5;
	auto src = makeSource(in, clock);
	ASSERT_TRUE(src.isOk());
	ASSERT_TRUE(src.value()->open().isOk());
	EXPECT_EQ(src.value()->info().width, 320);
	EXPECT_EQ(src.value()->info().frameCount, 5);
	EXPECT_FALSE(src.value()->info().live);
	in.source = "camera:0";
#if MOODCAM_HAVE_LIBCAMERA
	// Not opened here: libcamera's manager does not run under qemu-user (the CLI test opens it).
	auto cam = makeSource(in, clock);
	ASSERT_TRUE(cam.isOk()) << cam.status().message();
	EXPECT_NE(dynamic_cast<ResilientSource *>(cam.value().get()), nullptr);
#else
	EXPECT_EQ(makeSource(in, clock).status().code(), StatusCode::Unavailable);
#endif
}

TEST(PlatformFactory, V4l2SinkNamesAMissingLoopbackNode)
{
	OutputConfig out;
	out.sink = "v4l2:/nonexistent/video10";
	auto sink = makeSink(out);
	ASSERT_TRUE(sink.isOk()) << sink.status().message();
	EXPECT_NE(sink.value()->description().find("/nonexistent/video10"), std::string::npos) << sink.value()->description();
	const Status s = sink.value()->open({ 640, 480, 30.0 });
	ASSERT_FALSE(s.isOk());
	EXPECT_EQ(s.code(), StatusCode::NotFound) << s.message();
	EXPECT_NE(s.message().find("/nonexistent/video10"), std::string::npos) << s.message();
	out.sink = "hdmi:/nonexistent/card0";
#if MOODCAM_HAVE_DRM
	auto hdmi = makeSink(out);
	ASSERT_TRUE(hdmi.isOk());
	const Status hs = hdmi.value()->open({ 640, 480, 30.0 });
	ASSERT_FALSE(hs.isOk());
	EXPECT_NE(hs.message().find("/nonexistent/card0"), std::string::npos) << hs.message();
#else
	EXPECT_EQ(makeSink(out).status().code(), StatusCode::Unavailable);
#endif
}

TEST(PlatformFactory, HdmiSinksTakeTheirCardAndHowTheyDraw)
{
	OutputConfig out;
	for (const char *sink : { "hdmi", "hdmi:/nonexistent/card7", "hdmi-gl", "hdmi-gl:/nonexistent/card7" }) {
		out.sink = sink;
		auto made = makeSink(out);
#if MOODCAM_HAVE_DRM
		ASSERT_TRUE(made.isOk()) << sink << ": " << made.status().message();
		const std::string card = std::string(sink).find(':') != std::string::npos ? "/nonexistent/card7" : "the first of";
		EXPECT_NE(made.value()->description().find("hdmi on " + card), std::string::npos) << made.value()->description();
		// A card that is not there: named, with the cause. (Not the search: it would take a display.)
		if (card == "the first of")
			continue;
		Status st = made.value()->open(SinkFormat { 64, 48, 30.0 });
		ASSERT_FALSE(st.isOk()) << sink;
		EXPECT_NE(st.message().find("open on /nonexistent/card7: No such file or directory"), std::string::npos) << st.message();
#else
		EXPECT_EQ(made.status().code(), StatusCode::Unavailable) << sink;
#endif
	}
	out.sink = "hdmi-glx";
	EXPECT_FALSE(makeSink(out).isOk());
}
