// Command-line options of the moodcam firmware.
#pragma once

#include "core/base/status.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace moodcam {

struct Options {
	std::optional<std::string> configPath;
	std::optional<std::string> input;
	std::optional<std::string> output;
	std::optional<std::int64_t> frames;
	std::optional<std::string> expression;
	std::optional<std::pair<int, int>> size;
	std::optional<std::string> modelDir; // replaces the folder of every [models] file but the detector
	std::optional<std::string> trace; // one CSV row per frame that goes out
	bool stats = false;
	bool sideBySide = false; // the output shows the input on the left, the result on the right
	bool help = false;
	bool version = false;
};

// Parses argv (without argv[0]). Errors name the flag and the value.
Result<Options> parseOptions(const std::vector<std::string> &args);

const char *usageText() noexcept;

} // namespace moodcam
