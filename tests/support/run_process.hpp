// Runs one of our binaries as a child process and captures its output, for end-to-end tests.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace moodcam::test {

struct ProcessResult {
	int exitCode = -1; // -1 when killed by a signal
	int signal = 0;
	std::string out;
	std::string err;
};

// Path of a program in the build's bin/ folder.
std::string binPath(const std::string &name);

// Runs argv[0] with arguments; under a cross build the emulator in MOODCAM_EXEC_WRAPPER goes first.
ProcessResult runProcess(const std::vector<std::string> &argv);

// A running child whose stdout/stderr go to files; for signal tests.
class Child
{
public:
	explicit Child(const std::vector<std::string> &argv, const std::string &outFile, const std::string &errFile);
	~Child();
	int pid() const { return pid_; }
	void signal(int sig);
	// Waits up to timeout; false when the child is still running then.
	bool wait(std::chrono::milliseconds timeout, ProcessResult &result);

private:
	int pid_ = -1;
	std::string outFile_, errFile_;
};

std::string readFile(const std::string &path);

} // namespace moodcam::test
