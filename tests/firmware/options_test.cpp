// Flags: each value is checked where it is read; unknown flags are refused by name.
#include "firmware/options.hpp"

#include <gtest/gtest.h>

using namespace moodcam;

TEST(Options, ParsesEveryFlag)
{
	Result<Options> r = parseOptions({ "--config", "a.toml", "--input", "in.mp4", "--output=out.mp4", "--frames", "12", "--expression",
					   "happy", "--size", "640x480", "--stats" });
	ASSERT_TRUE(r.isOk()) << r.status().message();
	const Options &o = r.value();
	EXPECT_EQ(*o.configPath, "a.toml");
	EXPECT_EQ(*o.input, "in.mp4");
	EXPECT_EQ(*o.output, "out.mp4");
	EXPECT_EQ(*o.frames, 12);
	EXPECT_EQ(*o.expression, "happy");
	EXPECT_EQ(o.size->first, 640);
	EXPECT_EQ(o.size->second, 480);
	EXPECT_TRUE(o.stats);
}

TEST(Options, BadValuesAreNamed)
{
	EXPECT_EQ(parseOptions({ "--frames", "ten" }).status().message(), "--frames 'ten': expected a whole number >= 0");
	EXPECT_EQ(parseOptions({ "--frames", "-1" }).status().message(), "--frames '-1': expected a whole number >= 0");
	EXPECT_EQ(parseOptions({ "--input" }).status().message(), "--input: needs a value");
	EXPECT_EQ(parseOptions({ "--colour" }).status().message(), "unknown option '--colour' (see --help)");
	EXPECT_NE(parseOptions({ "--size", "640" }).status().message().find("expected WxH"), std::string::npos);
}
