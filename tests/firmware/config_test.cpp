// Config: the shipped file equals the built-in defaults; every bad value is named with its reason.
#include "firmware/config.hpp"

#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

using namespace moodcam;

namespace {

std::string errorOf(const std::string &toml)
{
	Result<Config> r = loadConfigText(toml, "test.toml");
	return r.isOk() ? std::string("(accepted)") : r.status().message();
}

} // namespace

TEST(Config, ShippedFileEqualsTheBuiltInDefaults)
{
	Result<Config> shipped = loadConfigFile(MOODCAM_SOURCE_DIR "/config/moodcam.toml");
	ASSERT_TRUE(shipped.isOk()) << shipped.status().message();
	EXPECT_TRUE(shipped.value() == Config {});
}

TEST(Config, ReadsEverySection)
{
	Result<Config> r = loadConfigText(R"(
[input]
source = "clip.mp4"
width = 640
height = 480
fps = 25
frames = 99
realtime = true
[output]
sink = "out/"
codec = "MJPG"
v4l2_format = "nv12"
[effect]
expression = "surprised"
intensity = 0.5
transition_ms = 100
[buttons]
chip = "gpiochip4"
debounce_ms = 30
long_press_ms = 1500
led_line = 5
map = [ { line = 3, action = "passthrough" } ]
[models]
landmarks = "l.mcm"
[log]
level = "debug"
health_interval_s = 5
min_fps = 24
[budgets]
fit_ms = 2.0
[pipeline]
queue_depth = 3
)",
					  "full.toml");
	ASSERT_TRUE(r.isOk()) << r.status().message();
	const Config &c = r.value();
	EXPECT_EQ(c.input.source, "clip.mp4");
	EXPECT_EQ(c.input.width, 640);
	EXPECT_DOUBLE_EQ(c.input.fps, 25.0);
	EXPECT_EQ(c.input.frames, 99);
	EXPECT_TRUE(c.input.realtime);
	EXPECT_EQ(c.output.v4l2Format, PixelFormat::Nv12);
	EXPECT_EQ(c.output.codec, "MJPG");
	EXPECT_EQ(c.effect.expression, Expression::Surprised);
	EXPECT_DOUBLE_EQ(c.effect.intensity, 0.5);
	EXPECT_EQ(c.buttons.ledLine, 5);
	ASSERT_EQ(c.buttons.map.size(), 1u);
	EXPECT_EQ(c.buttons.map[0].action, "passthrough");
	EXPECT_EQ(c.models.landmarks, "l.mcm");
	EXPECT_EQ(c.models.faceModel, ModelsConfig {}.faceModel);
	EXPECT_EQ(c.log.level, LogLevel::Debug);
	EXPECT_DOUBLE_EQ(c.budgets.fitMs, 2.0);
	EXPECT_EQ(c.pipeline.queueDepth, 3);
}

TEST(Config, UnknownKeysAreNamed)
{
	EXPECT_EQ(errorOf("[input]\nsorce = \"x\"\n"), "config 'test.toml': unknown key 'input.sorce'");
	EXPECT_EQ(errorOf("[inputs]\nsource = \"x\"\n"), "config 'test.toml': unknown key 'inputs'");
	EXPECT_EQ(errorOf("top = 1\n"), "config 'test.toml': unknown key 'top'");
	EXPECT_EQ(errorOf("[buttons]\nmap = [ { line = 1, action = \"happy\", hold = 2 } ]\n"),
		  "config 'test.toml': unknown key 'buttons.map[0].hold'");
}

TEST(Config, WrongTypesAreNamedWithTheValue)
{
	EXPECT_EQ(errorOf("[input]\nwidth = \"wide\"\n"), "config 'test.toml': input.width: expected an integer, got a string \"wide\"");
	EXPECT_EQ(errorOf("[input]\nrealtime = 1\n"), "config 'test.toml': input.realtime: expected a boolean, got an integer 1");
	EXPECT_EQ(errorOf("[effect]\nintensity = \"max\"\n"),
		  "config 'test.toml': effect.intensity: expected a number, got a string \"max\"");
	EXPECT_EQ(errorOf("input = 3\n"), "config 'test.toml': input: expected a table, got an integer");
	EXPECT_EQ(errorOf("[input]\nwidth = [1, 2]\n"), "config 'test.toml': input.width: expected an integer, got an array");
	EXPECT_EQ(errorOf("[buttons]\nmap = [ 1 ]\n"),
		  "config 'test.toml': buttons.map[0]: expected a table { line = N, action = \"...\" }, got an integer");
}

TEST(Config, OutOfRangeValuesSayTheRange)
{
	EXPECT_EQ(errorOf("[input]\nwidth = 99999\n"), "config 'test.toml': input.width = 99999: out of range, must be 0..4096");
	EXPECT_EQ(errorOf("[effect]\nintensity = 1.5\n"), "config 'test.toml': effect.intensity = 1.5: out of range, must be 0..1");
	EXPECT_EQ(errorOf("[budgets]\nfit_ms = 0\n"), "config 'test.toml': budgets.fit_ms = 0: out of range, must be > 0 and <= 10000");
	EXPECT_EQ(errorOf("[pipeline]\nqueue_depth = 9\n"), "config 'test.toml': pipeline.queue_depth = 9: out of range, must be 1..8");
	EXPECT_EQ(errorOf("[input]\nwidth = 641\nheight = 480\n"),
		  "config 'test.toml': input.width x input.height = 641x480: must be even and within 16x16..4096x4096");
	EXPECT_EQ(errorOf("[input]\nwidth = 0\nheight = 480\n"),
		  "config 'test.toml': input.width x input.height = 0x480: set both to 0 (the input's size) or both to a size");
}

TEST(Config, UnknownChoicesListWhatIsAllowed)
{
	const std::string e = errorOf("[effect]\nexpression = \"smug\"\n");
	EXPECT_EQ(e, "config 'test.toml': effect.expression = \"smug\": unknown value, must be one of neutral, happy, sad, angry, "
		     "surprised, disgusted, fearful");
	EXPECT_EQ(errorOf("[log]\nlevel = \"loud\"\n"),
		  "config 'test.toml': log.level = \"loud\": unknown value, must be one of error, warn, info, debug");
	EXPECT_NE(errorOf("[buttons]\nmap = [ { line = 1, action = \"dance\" } ]\n")
			  .find("buttons.map[0].action = \"dance\": unknown action"),
		  std::string::npos);
	EXPECT_EQ(errorOf("[buttons]\nmap = [ { line = 1, action = \"happy\" }, { line = 1, action = \"sad\" } ]\n"),
		  "config 'test.toml': buttons.map[1].line = 1: this line is already mapped");
}

TEST(Config, SyntaxErrorsGiveLineAndColumn)
{
	const std::string e = errorOf("[input]\nwidth = = 3\n");
	EXPECT_EQ(e.rfind("config 'test.toml' line 2, column ", 0), 0u) << e;
}

TEST(Config, MissingFileAndFolder)
{
	Result<Config> a = loadConfigFile("/nonexistent/moodcam.toml");
	ASSERT_FALSE(a.isOk());
	EXPECT_EQ(a.status().message(), "config '/nonexistent/moodcam.toml': no such file");
	moodcam::test::TempDir dir;
	Result<Config> b = loadConfigFile(dir.path());
	ASSERT_FALSE(b.isOk());
	EXPECT_NE(b.status().message().find("is a folder"), std::string::npos);
}

TEST(Config, OnlyBoundedRegularFilesAreRead)
{
	for (const char *device : { "/dev/zero", "/dev/urandom" }) {
		Result<Config> r = loadConfigFile(device);
		ASSERT_FALSE(r.isOk());
		EXPECT_NE(r.status().message().find("not a regular file"), std::string::npos) << r.status().message();
	}
	moodcam::test::TempDir dir;
	const std::string fifo = dir / "fifo.toml";
	ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
	Result<Config> f = loadConfigFile(fifo); // no writer: must not wait for one
	ASSERT_FALSE(f.isOk());
	EXPECT_NE(f.status().message().find("not a regular file"), std::string::npos) << f.status().message();
	const std::string big = dir / "big.toml";
	{
		std::ofstream out(big);
		const std::string comment = "# " + std::string(1000, 'x') + "\n";
		for (long written = 0; written <= kMaxConfigBytes; written += static_cast<long>(comment.size()))
			out << comment;
	}
	Result<Config> b = loadConfigFile(big);
	ASSERT_FALSE(b.isOk());
	EXPECT_NE(b.status().message().find("larger than the 1024 KiB"), std::string::npos) << b.status().message();
	// Just under the limit is read.
	std::filesystem::resize_file(big, static_cast<std::uintmax_t>(kMaxConfigBytes) - 2000);
	std::ofstream(big, std::ios::app) << "\n[effect]\nexpression = \"sad\"\n";
	Result<Config> ok = loadConfigFile(big);
	ASSERT_TRUE(ok.isOk()) << ok.status().message();
	EXPECT_EQ(ok.value().effect.expression, Expression::Sad);
}

TEST(Config, CommandLineChecks)
{
	Config c;
	EXPECT_TRUE(setExpression("--expression", "angry", c).isOk());
	EXPECT_EQ(c.effect.expression, Expression::Angry);
	const Status s = setExpression("--expression", "bogus", c);
	EXPECT_EQ(s.message().rfind("--expression 'bogus': unknown expression", 0), 0u) << s.message();
	EXPECT_FALSE(checkFrameSize("--size", 15, 16).isOk());
	EXPECT_TRUE(checkFrameSize("--size", 0, 0).isOk());
}

TEST(Config, V4l2FormatMustBeYuyvOrNv12)
{
	EXPECT_EQ(errorOf("[output]\nv4l2_format = \"rgb888\"\n"),
		  "config 'test.toml': output.v4l2_format = \"rgb888\": must be \"yuyv\" or \"nv12\"");
}
