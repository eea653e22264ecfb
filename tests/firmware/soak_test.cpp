// Two minutes of the whole pipeline on a live (paced) face: memory stays flat after warm-up and
// the frame rate does not drift. Labelled "soak": `ctest -LE soak` leaves it out.
#include "tests/support/cv_images.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

using namespace moodcam::test;

namespace {

// The process's resident memory, kB (VmRSS), or -1.
long residentKb(int pid)
{
	std::ifstream status("/proc/" + std::to_string(pid) + "/status");
	std::string line;
	while (std::getline(status, line))
		if (line.rfind("VmRSS:", 0) == 0)
			return std::stol(line.substr(6));
	return -1;
}

} // namespace

TEST(Soak, TwoMinutesLiveKeepMemoryFlatAndTheFrameRateSteady)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/face_model.mcm"))
		GTEST_SKIP() << "needs the demo clip and the converted models (native build)";
	TempDir dir;
	ASSERT_TRUE(saveVideoFrame(demo, 10, dir / "face.png"));
	std::ofstream(dir / "live.toml") << "[input]\nrealtime = true\n[log]\nhealth_interval_s = 10\n";
	constexpr int kSeconds = 120;
	Child child({ binPath("moodcam"), "--config", dir / "live.toml", "--input", dir / "face.png", "--frames",
		      std::to_string(kSeconds * 30), "--output", "null", "--model-dir", MOODCAM_MODEL_DIR, "--expression", "sad" },
		    dir / "out.txt", dir / "err.txt");
	// Resident memory every 5 s; the first 20 s are the warm-up (the person learnt, buffers grown).
	std::vector<long> rss;
	const auto start = std::chrono::steady_clock::now();
	ProcessResult r;
	bool done = false;
	while (!done) {
		std::this_thread::sleep_for(std::chrono::seconds(5));
		if (std::chrono::steady_clock::now() - start < std::chrono::seconds(kSeconds - 2))
			rss.push_back(residentKb(child.pid()));
		done = child.wait(std::chrono::milliseconds(1), r);
		ASSERT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(kSeconds + 30)) << "still running";
	}
	ASSERT_EQ(r.exitCode, 0) << r.err;
	ASSERT_GE(rss.size(), 10u);
	const long warm = rss[4]; // at 25 s
	long most = 0;
	for (std::size_t i = 4; i < rss.size(); ++i)
		most = std::max(most, rss[i]);
	std::printf("soak: resident %ld kB at 25 s, at most %ld kB after, %ld kB at the end\n", warm, most, rss.back());
	EXPECT_LE(most - warm, 2048) << "memory grew after the warm-up";
	// The health records' frame rate: every ten seconds, none below the input's rate by more than
	// a few frames, the last as high as the first.
	std::vector<double> fps;
	for (auto at = r.err.find(" fps="); at != std::string::npos; at = r.err.find(" fps=", at + 1))
		fps.push_back(std::stod(r.err.substr(at + 5)));
	ASSERT_GE(fps.size(), 10u) << r.err;
	for (std::size_t i = 1; i < fps.size(); ++i) // the first covers the start
		EXPECT_GE(fps[i], 27.0) << "record " << i;
	EXPECT_GE(fps.back(), fps[1] - 1.0);
}
