// moodcam firmware entry point: options -> config -> platform_factory -> frame loop (see app.cpp).
#include "firmware/app.hpp"

#include "core/base/error_text.hpp"
#include "platform/system/stderr_filter.hpp"

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char **argv)
{
	// Only our lines reach stderr (the libraries' go to the debug log): a failure is one line.
	moodcam::StderrFilter filter;
	try {
		return moodcam::runApp(std::vector<std::string>(argv + 1, argv + argc), &filter);
	} catch (const std::exception &e) {
		// Every expected failure is a Status; this is the last line of defence, still one line.
		std::fprintf(stderr, "moodcam: error: unexpected failure: %s\n", moodcam::oneLine(e.what()).c_str());
		return moodcam::kExitRuntime;
	}
}
