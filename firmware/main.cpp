// moodcam firmware entry point: options -> config -> platform_factory -> frame loop (see app.cpp).
#include "firmware/app.hpp"

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char **argv)
{
	try {
		return moodcam::runApp(std::vector<std::string>(argv + 1, argv + argc));
	} catch (const std::exception &e) {
		// Every expected failure is a Status; this is the last line of defence, still one line.
		std::fprintf(stderr, "moodcam: error: unexpected failure: %s\n", e.what());
		return moodcam::kExitRuntime;
	}
}
