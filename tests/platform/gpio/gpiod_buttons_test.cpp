// The libgpiod adapter: missing chips and bad maps are refused by name; real-chip tests need /dev/gpiochip0.
#include "platform/gpio/gpiod_buttons.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace moodcam {
namespace {

constexpr const char *kRealChip = "/dev/gpiochip0";

// Why the real-chip tests cannot run here; empty when they can.
std::string realChipMissing()
{
	if (!std::filesystem::exists(kRealChip))
		return std::string("no ") + kRealChip + " on this machine";
	if (::access(kRealChip, R_OK | W_OK) != 0)
		return std::string("no read and write access to ") + kRealChip + " (add the user to the gpio group)";
	return {};
}

std::string refusal(const std::string &chip, const std::vector<int> &lines, int ledLine, StatusCode code)
{
	auto r = GpiodButtons::open(chip, lines, ledLine);
	EXPECT_FALSE(r);
	if (r)
		return {};
	EXPECT_EQ(r.status().code(), code) << r.status().message();
	return r.status().message();
}

TEST(GpiodButtons, MissingChipIsNamedWithTheErrnoText)
{
	const std::string chip = "gpiochip-moodcam-missing";
	EXPECT_EQ(refusal(chip, { 17 }, -1, StatusCode::NotFound), "GPIO chip '" + chip + "': No such file or directory");
	EXPECT_EQ(refusal("/nonexistent/gpiochip0", { 17 }, -1, StatusCode::NotFound),
		  "GPIO chip '/nonexistent/gpiochip0': No such file or directory");
	if (!std::filesystem::exists("/dev/gpiochip0")) {
		EXPECT_EQ(refusal("gpiochip0", { 17, 27 }, 5, StatusCode::NotFound), "GPIO chip 'gpiochip0': No such file or directory");
	}
}

TEST(GpiodButtons, BadMapsAreRefusedBeforeTheChipIsOpened)
{
	const std::string chip = "gpiochip-moodcam-missing";
	const auto bad = StatusCode::InvalidArgument;
	EXPECT_EQ(refusal(chip, {}, -1, bad), "GPIO chip '" + chip + "': 0 button lines, must be 1..8");
	EXPECT_EQ(refusal(chip, std::vector<int>(9, 1), -1, bad), "GPIO chip '" + chip + "': 9 button lines, must be 1..8");
	EXPECT_EQ(refusal(chip, { 17, -3 }, -1, bad), "GPIO chip '" + chip + "' line -3: not a line number");
	EXPECT_EQ(refusal(chip, { 17, 27, 17 }, -1, bad), "GPIO chip '" + chip + "' line 17: used by two buttons");
	EXPECT_EQ(refusal(chip, { 17, 27 }, 27, bad), "GPIO chip '" + chip + "' line 27: both a button and the LED");
	EXPECT_EQ(refusal(chip, { 17 }, -2, bad), "GPIO chip '" + chip + "' LED line -2: must be -1 (none) or a line number");
}

TEST(GpiodButtons, RealChipNamesALineItDoesNotHave)
{
	if (const std::string why = realChipMissing(); !why.empty())
		GTEST_SKIP() << why;
	const std::string message = refusal(kRealChip, { 100000 }, -1, StatusCode::Unavailable);
	EXPECT_EQ(message.rfind(std::string("GPIO chip '") + kRealChip + "' line 100000: no such line: ", 0), 0u) << message;
}

TEST(GpiodButtons, RealLineIsRequestedWaitedOnAndReleased)
{
	if (const std::string why = realChipMissing(); !why.empty())
		GTEST_SKIP() << why;
	const char *lineText = std::getenv("MOODCAM_TEST_GPIO_LINE");
	if (!lineText)
		GTEST_SKIP() << "set MOODCAM_TEST_GPIO_LINE to a free line of " << kRealChip << " to request it";
	const int line = std::atoi(lineText);

	ButtonPressMachine machine;
	ASSERT_TRUE(machine.configure({}, 1).isOk());
	{
		auto buttons = GpiodButtons::open(kRealChip, { line }, -1);
		ASSERT_TRUE(buttons) << buttons.status().message();
		EXPECT_EQ((*buttons)->lineCount(), 1);
		EXPECT_TRUE((*buttons)->waitEvents(10, machine)) << (*buttons)->lastError();
		(*buttons)->setLed(true); // no LED: must be a harmless no-op
		// Requested again while held: the kernel refuses, and the message names the line.
		auto twice = GpiodButtons::open(kRealChip, { line }, -1);
		ASSERT_FALSE(twice);
		EXPECT_NE(twice.status().message().find("line " + std::to_string(line) + ": cannot request edge events"), std::string::npos)
			<< twice.status().message();
	}
	// The destructor released the line, so it can be requested again.
	auto again = GpiodButtons::open(kRealChip, { line }, -1);
	EXPECT_TRUE(again) << again.status().message();
}

} // namespace
} // namespace moodcam
