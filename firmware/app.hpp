// The firmware's life cycle: options -> config -> back ends -> frame loop -> report.
#pragma once

#include <string>
#include <vector>

namespace moodcam {

// Exit codes of moodcam.
enum ExitCode : int {
	kExitOk = 0,
	kExitRuntime = 1, // the input or output failed while running
	kExitUsage = 2, // bad flags or config
	kExitInput = 3, // the input could not be opened
	kExitOutput = 4, // the output could not be opened or finalised
};

class StderrFilter;

// Runs the firmware with argv (without argv[0]); returns the exit code. filter (may be null):
// the libraries' lines on stderr are shown once the config asks for the debug log.
int runApp(const std::vector<std::string> &args, StderrFilter *filter = nullptr);

} // namespace moodcam
