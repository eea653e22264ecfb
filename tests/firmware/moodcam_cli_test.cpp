// The moodcam binary end to end: lossless passthrough, frame counts, one-line errors with exit
// codes for bad config, input and output, and a clean stop on SIGINT/SIGTERM.
#include "tests/support/cv_images.hpp"
#include "tests/support/run_process.hpp"
#include "tests/support/temp_dir.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include <fcntl.h>
#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <thread>

using namespace moodcam::test;

namespace {

const std::string kShippedConfig = MOODCAM_SOURCE_DIR "/config/moodcam.toml";

// The shipped config unless the test names one: an installed /etc/moodcam/moodcam.toml must not
// change what the tests see.
ProcessResult runMoodcam(std::vector<std::string> args)
{
	if (std::find(args.begin(), args.end(), "--config") == args.end()) {
		args.insert(args.begin(), kShippedConfig);
		args.insert(args.begin(), "--config");
	}
	args.insert(args.begin(), binPath("moodcam"));
	return runProcess(args);
}

std::vector<std::string> lines(const std::string &text)
{
	std::vector<std::string> out;
	std::size_t start = 0;
	while (start < text.size()) {
		const std::size_t end = text.find('\n', start);
		out.push_back(text.substr(start, end - start));
		if (end == std::string::npos)
			break;
		start = end + 1;
	}
	return out;
}

// A failure is one "moodcam: error:" line on stderr (the last one), a given exit code, and no
// signal. The decoders' own complaints ("libpng error: Read Error") are not shown: every line is ours.
void expectOneLineError(const ProcessResult &r, int exitCode, const std::string &needle)
{
	EXPECT_EQ(r.signal, 0) << "crashed with signal " << r.signal;
	EXPECT_EQ(r.exitCode, exitCode) << r.err;
	const auto errLines = lines(r.err);
	int errors = 0;
	for (const auto &l : errLines) {
		errors += l.rfind("moodcam: error:", 0) == 0;
		EXPECT_EQ(l.rfind("moodcam", 0), 0u) << "a line not of ours on stderr: " << l;
	}
	EXPECT_EQ(errors, 1) << r.err;
	ASSERT_FALSE(errLines.empty());
	EXPECT_EQ(errLines.back().rfind("moodcam: error: ", 0), 0u) << r.err;
	EXPECT_NE(errLines.back().find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
}

std::string writeFile(const TempDir &dir, const std::string &name, const std::string &text)
{
	const std::string path = dir / name;
	std::ofstream(path) << text;
	return path;
}

} // namespace

TEST(MoodcamCli, PngSequencePassthroughIsBitExact)
{
	TempDir dir;
	std::filesystem::create_directory(dir / "in");
	std::vector<cv::Mat> frames;
	for (unsigned i = 0; i < 6; ++i) {
		frames.push_back(noiseImage(96, 64, i + 1));
		char name[32];
		std::snprintf(name, sizeof(name), "in/%03u.png", i);
		ASSERT_TRUE(cv::imwrite(dir / name, frames.back()));
	}
	const ProcessResult r = runMoodcam({ "--input", dir / "in", "--output", dir / "out/", "--size", "0x0" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	for (unsigned i = 0; i < frames.size(); ++i) {
		char name[32];
		std::snprintf(name, sizeof(name), "out/frame_%06u.png", i);
		const cv::Mat back = cv::imread(dir / name, cv::IMREAD_UNCHANGED);
		ASSERT_FALSE(back.empty()) << name;
		EXPECT_EQ(cv::norm(back, frames[i], cv::NORM_INF), 0.0) << name;
	}
	EXPECT_FALSE(std::filesystem::exists(dir / "out/frame_000006.png"));
}

TEST(MoodcamCli, VideoOutputHasAsManyFramesAsTheInput)
{
	TempDir dir;
	const ProcessResult a =
		runMoodcam({ "--input", "test-pattern", "--size", "320x240", "--frames", "45", "--output", dir / "in.mp4" });
	ASSERT_EQ(a.exitCode, 0) << a.err;
	const ProcessResult b = runMoodcam({ "--input", dir / "in.mp4", "--output", dir / "out.mp4", "--size", "0x0", "--stats" });
	ASSERT_EQ(b.exitCode, 0) << b.err;
	cv::VideoCapture cap(dir / "out.mp4");
	ASSERT_TRUE(cap.isOpened());
	int n = 0;
	cv::Mat f;
	while (cap.read(f)) {
		EXPECT_EQ(f.cols, 320);
		++n;
	}
	EXPECT_EQ(n, 45);
	EXPECT_NE(b.out.find("\"frames_in\":45,"), std::string::npos) << b.out;
	EXPECT_NE(b.out.find("\"frames_out\":45,"), std::string::npos) << b.out;
	EXPECT_EQ(lines(b.out).size(), 1u) << "--stats prints one JSON object on one line";
}

TEST(MoodcamCli, BadConfigIsOneLineAndExitCodeTwo)
{
	TempDir dir;
	expectOneLineError(runMoodcam({ "--config", writeFile(dir, "a.toml", "[input]\nsorce = \"x\"\n") }), 2,
			   "unknown key 'input.sorce'");
	expectOneLineError(runMoodcam({ "--config", writeFile(dir, "b.toml", "[input]\nfps = \"fast\"\n") }), 2,
			   "input.fps: expected a number, got a string \"fast\"");
	expectOneLineError(runMoodcam({ "--config", writeFile(dir, "c.toml", "[effect]\nintensity = 7\n") }), 2,
			   "effect.intensity = 7: out of range");
	expectOneLineError(runMoodcam({ "--config", dir / "missing.toml" }), 2, "missing.toml': no such file");
	expectOneLineError(runMoodcam({ "--config", "/dev/zero" }), 2, "not a regular file");
	// A long value is cut in the message, which says how long it was.
	const ProcessResult longValue =
		runMoodcam({ "--config", writeFile(dir, "e.toml", "[effect]\nexpression = \"" + std::string(100000, 'x') + "\"\n") });
	expectOneLineError(longValue, 2, "(100000 bytes)");
	EXPECT_LT(longValue.err.size(), 500u) << longValue.err.size();
	expectOneLineError(runMoodcam({ "--config", "/dev/urandom" }), 2, "not a regular file");
	expectOneLineError(runMoodcam({ "--config", writeFile(dir, "d.toml", "[input\n") }), 2, "line 1");
	expectOneLineError(runMoodcam({ "--expression", "smug" }), 2, "--expression 'smug': unknown expression");
	expectOneLineError(runMoodcam({ "--frames", "many" }), 2, "--frames 'many'");
	expectOneLineError(runMoodcam({ "--size", "33x20" }), 2, "--size = 33x20");
	expectOneLineError(runMoodcam({ "--bogus" }), 2, "unknown option '--bogus'");
}

TEST(MoodcamCli, UnreadableAndTruncatedInputs)
{
	TempDir dir;
	expectOneLineError(runMoodcam({ "--input", dir / "none.mp4", "--output", "null" }), 3, "none.mp4': no such file");
	expectOneLineError(runMoodcam({ "--input", writeFile(dir, "text.mp4", "not a video, just words"), "--output", "null" }), 3,
			   "text.mp4");

	ASSERT_TRUE(cv::imwrite(dir / "img.png", noiseImage(64, 64, 9)));
	std::filesystem::resize_file(dir / "img.png", 500);
	expectOneLineError(runMoodcam({ "--input", dir / "img.png", "--output", "null", "--frames", "3" }), 3, "cannot decode");

	// An MP4 cut in half has lost its index: it cannot be opened at all.
	const ProcessResult mp4 =
		runMoodcam({ "--input", "test-pattern", "--size", "320x240", "--frames", "60", "--output", dir / "clip.mp4" });
	ASSERT_EQ(mp4.exitCode, 0) << mp4.err;
	std::filesystem::resize_file(dir / "clip.mp4", std::filesystem::file_size(dir / "clip.mp4") / 2);
	expectOneLineError(runMoodcam({ "--input", dir / "clip.mp4", "--output", "null" }), 3, "clip.mp4");

	// An AVI cut in half opens and decodes its first half: the run must fail, not end "done".
	const std::string mjpg = writeFile(dir, "mjpg.toml", "[output]\ncodec = \"MJPG\"\n");
	const ProcessResult avi = runMoodcam(
		{ "--config", mjpg, "--input", "test-pattern", "--size", "320x240", "--frames", "60", "--output", dir / "clip.avi" });
	ASSERT_EQ(avi.exitCode, 0) << avi.err;
	std::filesystem::resize_file(dir / "clip.avi", std::filesystem::file_size(dir / "clip.avi") / 2);
	expectOneLineError(runMoodcam({ "--input", dir / "clip.avi", "--output", "null" }), 1, "truncated");
}

TEST(MoodcamCli, UnwritableOutput)
{
	TempDir dir;
	writeFile(dir, "plainfile", "x");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--frames", "2", "--output", dir / "plainfile/out.mp4" }), 4,
			   "is not a folder");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--frames", "2", "--output", dir / "nodir/out.mp4" }), 4,
			   "does not exist");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--frames", "2", "--output", dir / "out.webm" }), 4,
			   "unknown kind of output");
}

TEST(MoodcamCli, StopsCleanlyOnEveryStopSignal)
{
	// As fast as it goes (SIGTERM, SIGINT), and a still image paced like a live camera (SIGTERM).
	// Under the emulator everything, exit included, runs several times slower: 3 s there.
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	const long limitMs = wrapper && *wrapper ? 3000 : 1000;
	for (auto [sig, realtime] : { std::pair { SIGTERM, false }, std::pair { SIGINT, false }, std::pair { SIGTERM, true },
				      std::pair { SIGHUP, false }, std::pair { SIGQUIT, false }, std::pair { SIGUSR1, false } }) {
		SCOPED_TRACE("signal " + std::to_string(sig) + (realtime ? ", realtime" : ""));
		TempDir dir;
		std::string config = kShippedConfig, input = "test-pattern";
		if (realtime) {
			config = writeFile(dir, "live.toml", "[input]\nrealtime = true\n");
			input = dir / "still.png";
			ASSERT_TRUE(cv::imwrite(input, noiseImage(320, 240, 4)));
		}
		Child child({ binPath("moodcam"), "--config", config, "--input", input, "--size", "320x240", "--output", dir / "out.mp4",
			      "--stats" },
			    dir / "out.txt", dir / "err.txt");
		// Wait until frames flow ("running" is logged just before the loop starts).
		for (int i = 0; i < 1000 && readFile(dir / "err.txt").find("moodcam: running") == std::string::npos; ++i)
			std::this_thread::sleep_for(std::chrono::milliseconds(10));
		std::this_thread::sleep_for(std::chrono::milliseconds(300));
		const auto sent = std::chrono::steady_clock::now();
		child.signal(sig);
		ProcessResult r;
		ASSERT_TRUE(child.wait(std::chrono::seconds(5), r)) << "still running 5 s after signal " << sig;
		const auto stopMs = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - sent).count();
		EXPECT_LT(stopMs, limitMs);
		EXPECT_EQ(r.exitCode, 0) << r.err;
		EXPECT_NE(r.err.find("stopped by signal"), std::string::npos) << r.err;
		// The video was finalised: it opens and holds the frames the stats say were written.
		cv::VideoCapture cap(dir / "out.mp4");
		ASSERT_TRUE(cap.isOpened());
		const auto framesOut = r.out.find("\"frames_out\":");
		ASSERT_NE(framesOut, std::string::npos) << r.out;
		const long written = std::stol(r.out.substr(framesOut + 13));
		EXPECT_GT(written, 0);
		EXPECT_EQ(static_cast<long>(cap.get(cv::CAP_PROP_FRAME_COUNT)), written);
	}
}

// A run of a paced still image into dir/out.mp4 that goes on until stopped; waits until frames flow.
struct LiveRun {
	LiveRun(const TempDir &dir, const std::string &output, const std::string &name = "live")
		: input(dir / (name + ".png")), config(writeFile(dir, name + ".toml", "[input]\nrealtime = true\n"))
	{
		EXPECT_TRUE(cv::imwrite(input, noiseImage(320, 240, 4)));
		err = dir / (name + ".err");
		child.emplace(std::vector<std::string> { binPath("moodcam"), "--config", config, "--input", input, "--size", "320x240",
							 "--output", output, "--stats" },
			      dir / (name + ".out"), err);
		for (int i = 0; i < 1000 && readFile(err).find("moodcam: running") == std::string::npos; ++i)
			std::this_thread::sleep_for(std::chrono::milliseconds(10));
	}
	std::string input, config, err;
	std::optional<Child> child;
};

long framesOutOf(const std::string &stats)
{
	const auto at = stats.find("\"frames_out\":");
	return at == std::string::npos ? -1 : std::stol(stats.substr(at + 13));
}

int framesIn(const std::string &video)
{
	cv::VideoCapture cap(video);
	cv::Mat m;
	int n = 0;
	while (cap.isOpened() && cap.read(m))
		++n;
	return n;
}

TEST(MoodcamCli, SigpipeIsIgnored)
{
	TempDir dir;
	LiveRun run(dir, dir / "out.mp4");
	run.child->signal(SIGPIPE);
	ProcessResult r;
	EXPECT_FALSE(run.child->wait(std::chrono::milliseconds(300), r)) << "SIGPIPE ended the run: " << r.err;
	run.child->signal(SIGTERM);
	ASSERT_TRUE(run.child->wait(std::chrono::seconds(5), r));
	EXPECT_EQ(r.exitCode, 0) << r.err;
	EXPECT_EQ(framesIn(dir / "out.mp4"), framesOutOf(r.out));
}

TEST(MoodcamCli, AnOutputThatIsTheInputIsRefused)
{
	TempDir dir;
	const std::string clip = dir / "a.mp4";
	ASSERT_EQ(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "20", "--output", clip }).exitCode, 0);
	std::filesystem::create_hard_link(clip, dir / "hard.mp4");
	for (const std::string &out : { clip, dir / "hard.mp4" })
		expectOneLineError(runMoodcam({ "--input", clip, "--output", out }), 4, "is the input");
	expectOneLineError(runMoodcam({ "--input", clip, "--output", "null", "--trace", clip }), 4, "is the input");
	EXPECT_EQ(framesIn(clip), 20);

	std::filesystem::create_directory(dir / "in");
	for (int i = 0; i < 3; ++i)
		ASSERT_TRUE(cv::imwrite(dir / ("in/00" + std::to_string(i) + ".png"), noiseImage(32, 32, i)));
	const std::string before = readFile(dir / "in/001.png");
	expectOneLineError(runMoodcam({ "--input", dir / "in", "--output", dir / "in/%03d.png" }), 4, "into the input folder");
	expectOneLineError(runMoodcam({ "--input", dir / "in/001.png", "--output", dir / "in/%03d.png" }), 4, "over the input");
	EXPECT_EQ(readFile(dir / "in/001.png"), before);
}

TEST(MoodcamCli, AFailedOrStoppedRunKeepsTheExistingOutput)
{
	TempDir dir;
	const std::string out = dir / "out.mp4";
	ASSERT_EQ(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "30", "--output", out }).exitCode, 0);
	const std::string before = readFile(out);
	// A trace that cannot be written fails the run before a frame.
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "5", "--output", out, "--trace",
					dir / "nodir/t.csv" }),
			   4, "nodir");
	EXPECT_EQ(readFile(out), before);
	// A target the maps do not hold is refused at start, with those they hold.
	if (std::filesystem::exists(MOODCAM_MODEL_DIR "/expression_maps.mcm")) {
		const ProcessResult r = runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "5", "--output", out,
						     "--model-dir", MOODCAM_MODEL_DIR, "--expression", "fearful" });
		expectOneLineError(r, 2, "expression 'fearful': the expression maps have no mapping for it; they map neutral, happy");
		EXPECT_EQ(readFile(out), before);
	}
	// Stopped as soon as it starts: either before the first frame (the old video stays) or after
	// some (a whole new one). Never a stub.
	for (int delayMs : { 0, 20, 100 }) {
		SCOPED_TRACE("stopped after " + std::to_string(delayMs) + " ms");
		Child child({ binPath("moodcam"), "--config", kShippedConfig, "--input", "test-pattern", "--size", "64x48", "--output", out,
			      "--stats" },
			    dir / "o.txt", dir / "e.txt");
		std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
		child.signal(SIGTERM);
		ProcessResult r;
		ASSERT_TRUE(child.wait(std::chrono::seconds(5), r));
		const long written = framesOutOf(r.out);
		if (written > 0)
			EXPECT_EQ(framesIn(out), written) << r.err;
		else
			EXPECT_EQ(readFile(out), before) << r.err;
	}
}

TEST(MoodcamCli, SigtermEndsEveryPhaseOfStartUpWithinASecond)
{
	// The whole pipeline where its models are built (loading them is the longest set-up), stopped
	// at points from process start to frames flowing. Before the handlers are in (the first tens
	// of ms) the default action ends it, and nothing was opened yet.
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	const long limitMs = wrapper && *wrapper ? 3000 : 1000;
	TempDir dir;
	std::vector<std::string> args { binPath("moodcam"), "--config", kShippedConfig, "--input",	"test-pattern",
					"--size",	    "320x240",	"--output",	dir / "out.mp4" };
	if (std::filesystem::exists(MOODCAM_MODEL_DIR "/expression_maps.mcm"))
		args.insert(args.end(), { "--model-dir", MOODCAM_MODEL_DIR, "--expression", "happy" });
	for (int delayMs : { 0, 30, 100, 200, 400, 700, 1200 }) {
		SCOPED_TRACE("stopped after " + std::to_string(delayMs) + " ms");
		Child child(args, dir / "o.txt", dir / "e.txt");
		std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
		const auto sent = std::chrono::steady_clock::now();
		child.signal(SIGTERM);
		ProcessResult r;
		ASSERT_TRUE(child.wait(std::chrono::seconds(10), r)) << "still running 10 s after SIGTERM";
		const auto stopMs = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - sent).count();
		EXPECT_LT(stopMs, limitMs) << r.err;
		EXPECT_TRUE(r.exitCode == 0 || r.signal == SIGTERM) << r.exitCode << ", signal " << r.signal << ": " << r.err;
	}
}

// A small tmpfs of its own, unmounted again whatever the test does; needs CAP_SYS_ADMIN.
struct SmallDevice {
	explicit SmallDevice(const std::string &at, const char *options) : path(at)
	{
		std::filesystem::create_directories(at);
		mounted = ::mount("moodcam-test", at.c_str(), "tmpfs", 0, options) == 0;
		why = mounted ? "" : std::string(std::strerror(errno));
	}
	~SmallDevice()
	{
		if (mounted)
			::umount2(path.c_str(), MNT_DETACH);
	}
	bool remountReadOnly() { return ::mount(nullptr, path.c_str(), nullptr, MS_REMOUNT | MS_RDONLY, nullptr) == 0; }
	// Writes a file until the device refuses more.
	void fill(const std::string &name) const
	{
		const int fd = ::open((path + "/" + name).c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
		ASSERT_GE(fd, 0);
		const std::vector<char> block(4096, 'x');
		while (::write(fd, block.data(), block.size()) > 0) {
		}
		::close(fd);
	}
	std::string path, why;
	bool mounted = false;
};

std::vector<std::string> leftoversIn(const std::string &folder)
{
	std::vector<std::string> names;
	for (const auto &entry : std::filesystem::directory_iterator(folder))
		if (entry.path().filename().string().find(".moodcam-") != std::string::npos &&
		    entry.path().filename().string().find("-lock") == std::string::npos)
			names.push_back(entry.path().filename().string());
	return names;
}

TEST(MoodcamCli, AFullOrReadOnlyDeviceIsNamedAndTheExistingOutputKept)
{
	TempDir dir;
	SmallDevice device(dir / "small", "size=512k,mode=0755");
	if (!device.mounted)
		GTEST_SKIP() << "cannot mount a tmpfs here (" << device.why << "); needs root with CAP_SYS_ADMIN";
	const std::string out = device.path + "/out.mp4";
	ASSERT_EQ(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "10", "--output", out }).exitCode, 0);
	const std::string before = readFile(out);
	ASSERT_FALSE(before.empty());

	// No room at open, and no room part way (PNG frames): each says so, and nothing is left over.
	device.fill("fill");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--size", "320x240", "--frames", "200", "--output", out }), 4,
			   "output '" + out + "': no space left on the device");
	const ProcessResult frames =
		runMoodcam({ "--input", "test-pattern", "--size", "320x240", "--frames", "20", "--output", device.path + "/f_%03d.png" });
	EXPECT_NE(frames.exitCode, 0);
	EXPECT_NE(frames.err.find("no space left on the device"), std::string::npos) << frames.err;
	EXPECT_EQ(readFile(out), before);
	EXPECT_EQ(leftoversIn(device.path), std::vector<std::string> {});

	// Room for the open but not for the whole video: the run fails naming the cause, the old one stays.
	std::filesystem::remove(device.path + "/fill");
	const std::filesystem::space_info space = std::filesystem::space(device.path);
	{
		const int fd = ::open((device.path + "/fill").c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
		ASSERT_GE(fd, 0);
		ASSERT_EQ(::ftruncate(fd, 0), 0);
		const std::vector<char> block(4096, 'x');
		for (std::uintmax_t left = space.available; left > (300u << 10); left -= block.size())
			ASSERT_GT(::write(fd, block.data(), block.size()), 0);
		::close(fd);
	}
	const ProcessResult partway = runMoodcam({ "--input", "test-pattern", "--size", "320x240", "--frames", "300", "--output", out });
	EXPECT_NE(partway.exitCode, 0);
	EXPECT_NE(partway.err.find("moodcam: running"), std::string::npos) << "it should fail part way, not at open: " << partway.err;
	EXPECT_NE(partway.err.find("no space left on the device"), std::string::npos) << partway.err;
	EXPECT_EQ(readFile(out), before);
	EXPECT_EQ(leftoversIn(device.path), std::vector<std::string> {});

	ASSERT_TRUE(device.remountReadOnly()) << std::strerror(errno);
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "5", "--output", out }), 4,
			   "read-only file system");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--size", "64x48", "--frames", "5", "--output", "null", "--trace",
					device.path + "/t.csv" }),
			   4, "read-only file system");
	EXPECT_EQ(readFile(out), before);
}

TEST(MoodcamCli, ASecondInstanceOnTheSameOutputIsRefused)
{
	TempDir dir;
	LiveRun first(dir, dir / "out.mp4");
	expectOneLineError(runMoodcam({ "--input", "test-pattern", "--frames", "5", "--output", dir / "out.mp4" }), 4,
			   "in use by another moodcam");
	first.child->signal(SIGTERM);
	ProcessResult r;
	ASSERT_TRUE(first.child->wait(std::chrono::seconds(5), r));
	EXPECT_EQ(r.exitCode, 0) << r.err;
	const long written = framesOutOf(r.out);
	EXPECT_GT(written, 0);
	EXPECT_EQ(framesIn(dir / "out.mp4"), written) << "every frame the first instance wrote decodes";
}

TEST(MoodcamCli, FlagsOverrideTheConfigFile)
{
	TempDir dir;
	const std::string config = writeFile(dir, "c.toml",
					     "[input]\nsource = \"test-pattern\"\nwidth = 64\nheight = 32\nframes = 9\n"
					     "[effect]\nexpression = \"sad\"\n[output]\nsink = \"null\"\n");
	const ProcessResult fromFile = runMoodcam({ "--config", config, "--stats" });
	ASSERT_EQ(fromFile.exitCode, 0) << fromFile.err;
	EXPECT_NE(fromFile.out.find("\"frames_out\":9,"), std::string::npos) << fromFile.out;
	EXPECT_NE(fromFile.err.find("expression sad"), std::string::npos) << fromFile.err;

	const ProcessResult flags = runMoodcam(
		{ "--config", config, "--frames", "4", "--expression", "angry", "--output", dir / "f/", "--size", "48x16", "--stats" });
	ASSERT_EQ(flags.exitCode, 0) << flags.err;
	EXPECT_NE(flags.out.find("\"frames_out\":4,"), std::string::npos) << flags.out;
	EXPECT_NE(flags.err.find("expression angry"), std::string::npos) << flags.err;
	const cv::Mat last = cv::imread(dir / "f/frame_000003.png");
	EXPECT_EQ(last.cols, 48);
	EXPECT_FALSE(std::filesystem::exists(dir / "f/frame_000004.png"));
}

TEST(MoodcamCli, DemoClipPassesThroughWithEveryFrame)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo))
		GTEST_SKIP() << "no demo clip at " << demo << " (the native build makes it)";
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "decoding 150 HD frames under the emulator takes too long; the native run covers it";
	TempDir dir;
	const ProcessResult r = runMoodcam({ "--input", demo, "--output", dir / "out.mp4", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.out.find("\"frames_in\":150,\"frames_out\":150,\"frames_dropped\":0,"), std::string::npos) << r.out;
	cv::VideoCapture cap(dir / "out.mp4", cv::CAP_FFMPEG);
	ASSERT_TRUE(cap.isOpened());
	int n = 0;
	cv::Mat f;
	while (cap.read(f)) {
		ASSERT_EQ(f.cols, 1280);
		ASSERT_EQ(f.rows, 720);
		++n;
	}
	EXPECT_EQ(n, 150);
}

TEST(MoodcamCli, DemoClipTracksTheFaceInEveryFrame)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/landmarks.mcm"))
		GTEST_SKIP() << "needs the demo clip and the converted models (native build)";
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "decoding 150 HD frames under the emulator takes too long; the native run covers it";
	const ProcessResult r = runMoodcam({ "--input", demo, "--output", "null", "--model-dir", MOODCAM_MODEL_DIR, "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
	// One detection on the first frame, then tracked to the end; fitted in every frame, one person
	// calibrated and their appearance estimated.
	EXPECT_NE(r.out.find("\"faces\":150,\"detector_runs\":1}"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("\"fits\":150,\"calibrations\":1,\"appearances\":1}"), std::string::npos) << r.out;
	// Every fitted frame is mapped to the configured target; v* comes one frame late (Eq. 6, k = 1).
	// The astronaut smiles throughout: mapped from happy (relayed), not from neutral.
	const std::string mapped = "\"transformed\":149,\"unmapped\":0,\"relayed\":";
	const std::size_t at = r.out.find(mapped);
	ASSERT_NE(at, std::string::npos) << r.out;
	EXPECT_GE(std::atoi(r.out.c_str() + at + mapped.size()), 100) << r.out;
	// Composited from the frame the appearance is known on; never refused.
	EXPECT_NE(r.out.find("\"composite\":"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("\"late\":0,\"failed\":0}"), std::string::npos) << r.out;
	EXPECT_EQ(r.out.find("\"composited\":0,"), std::string::npos) << r.out;
}

TEST(MoodcamCli, SideBySideShowsTheInputLeftAndTheTransformedFaceRight)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/expression_maps.mcm"))
		GTEST_SKIP() << "needs the demo clip and the converted models (native build)";
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "decoding HD frames under the emulator takes too long; the native run covers it";
	TempDir dir;
	const ProcessResult r = runMoodcam({ "--input", demo, "--frames", "60", "--model-dir", MOODCAM_MODEL_DIR, "--expression", "sad",
					     "--side-by-side", "--output", dir / "%06d.png", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.out.find("\"frames_out\":60,"), std::string::npos) << r.out;
	cv::VideoCapture cap(demo, cv::CAP_FFMPEG);
	ASSERT_TRUE(cap.isOpened());
	cv::Mat input;
	int changed = 0;
	for (int i = 0; i < 60; ++i) {
		ASSERT_TRUE(cap.read(input));
		char name[32];
		std::snprintf(name, sizeof name, "/%06d.png", i);
		const cv::Mat both = cv::imread(dir.path() + name, cv::IMREAD_COLOR);
		ASSERT_EQ(both.cols, 2 * input.cols) << name;
		ASSERT_EQ(both.rows, input.rows);
		const cv::Mat left = both(cv::Rect(0, 0, input.cols, input.rows)),
			      right = both(cv::Rect(input.cols, 0, input.cols, input.rows));
		ASSERT_EQ(cv::norm(left, input, cv::NORM_INF), 0.0) << "frame " << i << ": the left half is the input as captured";
		changed += cv::norm(right, input, cv::NORM_INF) > 8.0;
	}
	EXPECT_GE(changed, 10) << "the face on the right is transformed once the person is calibrated";
}

TEST(MoodcamCli, BadExpressionMapsTurnOnlyTheTransformOff)
{
	if (!std::filesystem::exists(MOODCAM_MODEL_DIR "/face_model.mcm"))
		GTEST_SKIP() << "needs the converted models (native build)";
	TempDir dir;
	std::filesystem::create_directories(dir / "m");
	for (const char *f : { "landmarks.mcm", "detector.mcm", "face_model.mcm" })
		std::filesystem::copy_file(std::string(MOODCAM_MODEL_DIR "/") + f, dir / (std::string("m/") + f));
	{
		std::ofstream bad(dir / "m/expression_maps.mcm", std::ios::binary);
		bad << "MCM1 truncated";
	}
	const ProcessResult r = runMoodcam({ "--frames", "3", "--size", "64x48", "--model-dir", dir / "m", "--output", "null", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.err.find("warning: expression transform off: model '" + (dir / "m/expression_maps.mcm") + "'"), std::string::npos)
		<< r.err;
	EXPECT_NE(r.err.find("the face is tracked but not transformed"), std::string::npos) << r.err;
	EXPECT_NE(r.out.find("\"fit\""), std::string::npos) << r.out;
	EXPECT_EQ(r.out.find("\"transform\""), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("\"frames_out\":3,"), std::string::npos) << r.out;
}

TEST(MoodcamCli, MissingFaceModelTurnsOnlyTheFitOff)
{
	if (!std::filesystem::exists(MOODCAM_MODEL_DIR "/landmarks.mcm"))
		GTEST_SKIP() << "needs the converted landmark model (native build)";
	TempDir dir;
	std::filesystem::create_directories(dir / "m");
	std::filesystem::copy_file(MOODCAM_MODEL_DIR "/landmarks.mcm", dir / "m/landmarks.mcm");
	std::filesystem::copy_file(MOODCAM_MODEL_DIR "/detector.mcm", dir / "m/detector.mcm");
	const ProcessResult r = runMoodcam({ "--frames", "3", "--size", "64x48", "--model-dir", dir / "m", "--output", "null", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.err.find("warning: 3D fit off: model '" + (dir / "m/face_model.mcm") + "': cannot open"), std::string::npos) << r.err;
	EXPECT_NE(r.err.find("landmarks only"), std::string::npos) << r.err;
	EXPECT_NE(r.out.find("\"landmarks\""), std::string::npos) << r.out;
	EXPECT_EQ(r.out.find("\"fit\""), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("\"frames_out\":3,"), std::string::npos) << r.out;
}

TEST(MoodcamCli, MissingOrCorruptModelPassesFramesThroughWithAWarning)
{
	TempDir dir;
	const ProcessResult missing =
		runMoodcam({ "--frames", "3", "--size", "64x48", "--model-dir", dir / "none", "--output", dir / "a/", "--stats" });
	ASSERT_EQ(missing.exitCode, 0) << missing.err;
	EXPECT_NE(missing.err.find("warning: landmarks off: model '" + (dir / "none/landmarks.mcm") + "': cannot open"), std::string::npos)
		<< missing.err;
	EXPECT_NE(missing.err.find("frames pass through unchanged"), std::string::npos);
	EXPECT_NE(missing.out.find("\"frames_out\":3,"), std::string::npos) << missing.out;
	EXPECT_EQ(missing.out.find("\"landmarks\""), std::string::npos) << missing.out;

	std::filesystem::create_directories(dir / "bad");
	std::ofstream(dir / "bad/landmarks.mcm") << "MCM1 but then nothing sensible follows here at all";
	const ProcessResult corrupt =
		runMoodcam({ "--frames", "3", "--size", "64x48", "--model-dir", dir / "bad", "--output", dir / "b/" });
	ASSERT_EQ(corrupt.exitCode, 0) << corrupt.err;
	EXPECT_NE(corrupt.err.find("model '" + (dir / "bad/landmarks.mcm") + "': header checksum mismatch"), std::string::npos)
		<< corrupt.err;
	EXPECT_TRUE(std::filesystem::exists(dir / "b/frame_000002.png"));
}

TEST(MoodcamCli, HealthRecordsGoToStderrAndMoodcamHealthJudgesThem)
{
	TempDir dir;
	const std::string config = dir / "h.toml";
	std::ofstream(config) << "[input]\nsource = \"test-pattern\"\nwidth = 160\nheight = 120\nframes = 75\nrealtime = true\n"
				 "[log]\nhealth_interval_s = 1\n";
	const ProcessResult r = runProcess({ binPath("moodcam"), "--config", config, "--output", "null", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.err.find("moodcam: event ts="), std::string::npos) << r.err;
	// --stats covers the whole run: no record saw a latency past its max.
	const auto statsMax = r.out.find("\"latency\":{");
	ASSERT_NE(statsMax, std::string::npos) << r.out;
	const double maxMs = std::stod(r.out.substr(r.out.find("\"max_ms\":", statsMax) + 9));
	for (auto at = r.err.find("max_latency_ms="); at != std::string::npos; at = r.err.find("max_latency_ms=", at + 1))
		EXPECT_LE(std::stod(r.err.substr(at + 15)), maxMs + 0.01) << r.err << r.out;
	EXPECT_NE(r.err.find(" event=started detail=\"test pattern 160x120 live\""), std::string::npos) << r.err;
	EXPECT_NE(r.err.find(" event=ready "), std::string::npos) << r.err;
	EXPECT_NE(r.err.find(" event=stopped detail=\"done\""), std::string::npos) << r.err;
	int records = 0;
	for (auto at = r.err.find("moodcam: health ts="); at != std::string::npos; at = r.err.find("moodcam: health ts=", at + 1))
		++records;
	EXPECT_GE(records, 2) << r.err; // 2.5 s of frames, a record each second
	EXPECT_NE(r.err.find(" expression=neutral camera=ok"), std::string::npos) << r.err;

	std::ofstream(dir / "moodcam.log") << r.err;
	const ProcessResult verdict =
		runProcess({ binPath("moodcam-health"), "--log", dir / "moodcam.log", "--minutes", "10", "--min-fps", "5" });
	EXPECT_EQ(verdict.exitCode, 0) << verdict.out << verdict.err;
	EXPECT_EQ(verdict.out.rfind("ok: ", 0), 0u) << verdict.out;
	const ProcessResult strict =
		runProcess({ binPath("moodcam-health"), "--log", dir / "moodcam.log", "--minutes", "10", "--min-fps", "100" });
	EXPECT_EQ(strict.exitCode, 1);
	EXPECT_EQ(strict.out.rfind("unhealthy: FPS fell to ", 0), 0u) << strict.out;
}

TEST(MoodcamCli, LoopbackOutputThatIsNotThereIsExitFour)
{
	const ProcessResult r = runMoodcam({ "--frames", "2", "--size", "64x48", "--output", "v4l2:/nonexistent/video10" });
	EXPECT_EQ(r.exitCode, 4);
	EXPECT_NE(r.err.find("moodcam: error: open on /nonexistent/video10: No such file or directory"), std::string::npos) << r.err;
}

TEST(MoodcamCli, MissingCameraSendsTheUnavailableCardAndSaysSo)
{
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "libcamera's camera manager does not run under qemu-user";
	TempDir dir;
	const ProcessResult r = runMoodcam({ "--input", "camera:", "--size", "320x240", "--frames", "3", "--output", dir / "out/" });
	if (r.err.find("this build has no libcamera") != std::string::npos)
		GTEST_SKIP() << "built without libcamera";
	if (r.err.find("event=camera_lost") == std::string::npos && r.exitCode == 0 && r.err.find("no camera found") == std::string::npos)
		GTEST_SKIP() << "a camera is attached";
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.err.find("event=camera_lost detail=\"libcamera: no camera found (0 cameras)\""), std::string::npos) << r.err;
	const cv::Mat card = cv::imread(dir / "out/frame_000002.png");
	ASSERT_EQ(card.cols, 320);
	// The card's dark background, not a black or frozen frame.
	const cv::Vec3b corner = card.at<cv::Vec3b>(2, 2);
	EXPECT_EQ(corner, cv::Vec3b(48, 40, 36));
}

TEST(MoodcamCli, MissingWebcamSendsTheCardAndNamesTheDevice)
{
	TempDir dir;
	const ProcessResult r =
		runMoodcam({ "--input", "v4l2:/nonexistent/video0", "--size", "160x120", "--frames", "3", "--output", dir / "out/" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	EXPECT_NE(r.err.find("event=camera_lost detail=\""), std::string::npos) << r.err;
	EXPECT_NE(r.err.find("/nonexistent/video0"), std::string::npos) << r.err;
	const cv::Mat card = cv::imread(dir / "out/frame_000002.png");
	ASSERT_EQ(card.cols, 160);
	EXPECT_EQ(card.at<cv::Vec3b>(1, 1), cv::Vec3b(48, 40, 36));
}

TEST(MoodcamCli, HelpAndVersion)
{
	const ProcessResult h = runMoodcam({ "--help" });
	EXPECT_EQ(h.exitCode, 0);
	EXPECT_NE(h.out.find("usage: moodcam"), std::string::npos);
	const ProcessResult v = runMoodcam({ "--version" });
	EXPECT_EQ(v.exitCode, 0);
	EXPECT_EQ(v.out.rfind("moodcam ", 0), 0u);
}

namespace {

// The rows of a CSV file, each split at its commas.
std::vector<std::vector<std::string>> readCsv(const std::string &path)
{
	std::vector<std::vector<std::string>> rows;
	std::ifstream in(path);
	std::string line;
	while (std::getline(in, line)) {
		std::vector<std::string> cells;
		std::size_t start = 0;
		for (;;) {
			const std::size_t comma = line.find(',', start);
			cells.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
			if (comma == std::string::npos)
				break;
			start = comma + 1;
		}
		rows.push_back(std::move(cells));
	}
	return rows;
}

} // namespace

// A person appearing on a live input is learnt (identity, then the appearance solve) without
// holding up the frames: the fit stage's longest frame stays within two frame intervals.
TEST(MoodcamCli, APersonAppearingLiveDoesNotHoldUpTheFrames)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/face_model.mcm"))
		GTEST_SKIP() << "needs the demo clip and the converted models (native build)";
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "the emulator runs several times slower than the box: its frame times say nothing";
#ifndef NDEBUG
	GTEST_SKIP() << "a sanitized debug build runs several times slower than the box: its frame times say nothing";
#endif
	TempDir dir;
	ASSERT_TRUE(saveVideoFrame(demo, 10, dir / "face.png"));
	const ProcessResult r =
		runMoodcam({ "--config", writeFile(dir, "live.toml", "[input]\nrealtime = true\n"), "--input", dir / "face.png", "--frames",
			     "120", "--output", "null", "--model-dir", MOODCAM_MODEL_DIR, "--expression", "happy", "--stats" });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	const auto fit = r.out.find("\"fit\":{");
	ASSERT_NE(fit, std::string::npos) << r.out;
	EXPECT_NE(r.out.find("\"appearances\":1", fit), std::string::npos) << "the person was learnt: " << r.out;
	const double maxMs = std::stod(r.out.substr(r.out.find("\"max_ms\":", fit) + 9));
	EXPECT_LE(maxMs, 2 * 1000.0 / 30.0) << r.out;
}

TEST(MoodcamCli, TraceHasOneRowPerFrameWithWhatTheStagesDecided)
{
	const std::string demo = MOODCAM_DEMO_CLIP;
	if (!std::filesystem::exists(demo) || !std::filesystem::exists(MOODCAM_MODEL_DIR "/expression_maps.mcm"))
		GTEST_SKIP() << "needs the demo clip and the converted models (native build)";
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		GTEST_SKIP() << "decoding HD frames under the emulator takes too long; the native run covers it";
	TempDir dir;
	const std::string trace = dir / "trace.csv";
	const ProcessResult r = runMoodcam({ "--input", demo, "--frames", "60", "--output", "null", "--model-dir", MOODCAM_MODEL_DIR,
					     "--expression", "happy", "--trace", trace });
	ASSERT_EQ(r.exitCode, 0) << r.err;
	const auto rows = readCsv(trace);
	ASSERT_EQ(rows.size(), 61u) << "a header and one row per frame";
	const std::vector<std::string> &h = rows[0];
	// The columns moodcam-track writes, with the same names, then the mapping and the verdict.
	const std::vector<std::string> front { "frame",	   "time_s", "face",  "yaw_deg", "pitch_deg",
					       "roll_deg", "tx_cm",  "ty_cm", "tz_cm",	 "focal_px" };
	ASSERT_GE(h.size(), front.size() + 2 * 53 + 4);
	EXPECT_TRUE(std::equal(front.begin(), front.end(), h.begin()));
	auto column = [&](const std::string &name) { return std::find(h.begin(), h.end(), name) - h.begin(); };
	const auto smile = column("mouthSmile_L"), mapped = column("mapped_mouthSmile_L"), reason = column("reason");
	const auto output = column("output"), detection = column("detection");
	ASSERT_LT(mapped, static_cast<long>(h.size()));
	EXPECT_LT(smile, mapped);
	EXPECT_EQ(h.back(), "reason");
	std::map<std::string, int> reasons;
	for (std::size_t i = 1; i < rows.size(); ++i) {
		ASSERT_EQ(rows[i].size(), h.size()) << "row " << i;
		EXPECT_EQ(rows[i][0], std::to_string(i - 1)) << "frames in order, none missing";
		++reasons[rows[i][reason]];
		EXPECT_EQ(rows[i][output] == "composited", rows[i][reason] == "composited") << "row " << i;
	}
	EXPECT_EQ(rows[1][detection], "detected");
	EXPECT_EQ(rows[2][detection], "tracked");
	EXPECT_EQ(rows[1][reason], "calibrating") << "the person is learnt first";
	EXPECT_GT(reasons["composited"], 10);
	EXPECT_EQ(rows.back()[reason], "last_frame") << "the frame held back by the delay goes out as captured";
	// Once composited, the happy target's smile is there in v*.
	bool smiling = false;
	for (std::size_t i = 1; i < rows.size(); ++i)
		smiling = smiling || (rows[i][reason] == "composited" && std::stof(rows[i][mapped]) > 0.3f);
	EXPECT_TRUE(smiling);

	// No face at all: every frame says so.
	const std::string none = dir / "none.csv";
	const ProcessResult p = runMoodcam({ "--input", "test-pattern", "--frames", "10", "--size", "320x240", "--output", "null",
					     "--model-dir", MOODCAM_MODEL_DIR, "--trace", none });
	ASSERT_EQ(p.exitCode, 0) << p.err;
	const auto noFace = readCsv(none);
	ASSERT_EQ(noFace.size(), 11u);
	for (std::size_t i = 1; i + 1 < noFace.size(); ++i)
		EXPECT_EQ(noFace[i].back(), "no_face") << "row " << i;
	// A trace that cannot be written is an error naming it, before any frame.
	expectOneLineError(
		runMoodcam({ "--input", "test-pattern", "--frames", "1", "--output", "null", "--trace", dir / "no/such/dir/t.csv" }), 4,
		"trace '");
}
