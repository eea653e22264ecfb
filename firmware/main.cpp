// moodcam firmware entry point: options -> config -> platform_factory -> frame loop (see app.cpp).
#include "firmware/app.hpp"

#include <string>
#include <vector>

int main(int argc, char **argv) { return moodcam::runApp(std::vector<std::string>(argv + 1, argv + argc)); }
