// Child processes for end-to-end tests (fork/exec, output to temp files, timed wait).
#include "tests/support/run_process.hpp"

#include <csignal>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#ifndef MOODCAM_BIN_DIR
#define MOODCAM_BIN_DIR "."
#endif

namespace moodcam::test {

namespace {

std::vector<std::string> withWrapper(const std::vector<std::string> &argv)
{
	std::vector<std::string> full;
	const char *wrapper = std::getenv("MOODCAM_EXEC_WRAPPER");
	if (wrapper && *wrapper)
		full.emplace_back(wrapper);
	full.insert(full.end(), argv.begin(), argv.end());
	return full;
}

int spawn(const std::vector<std::string> &argv, const std::string &outFile, const std::string &errFile)
{
	const std::vector<std::string> full = withWrapper(argv);
	const pid_t pid = fork();
	if (pid == 0) {
		const int in = open("/dev/null", O_RDONLY);
		const int out = open(outFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
		const int err = open(errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
		dup2(in, 0);
		dup2(out, 1);
		dup2(err, 2);
		std::vector<char *> args;
		for (const auto &a : full)
			args.push_back(const_cast<char *>(a.c_str()));
		args.push_back(nullptr);
		execv(args[0], args.data());
		_exit(127);
	}
	return pid;
}

void fill(int status, ProcessResult &r)
{
	if (WIFEXITED(status)) {
		r.exitCode = WEXITSTATUS(status);
	} else if (WIFSIGNALED(status)) {
		r.exitCode = -1;
		r.signal = WTERMSIG(status);
	}
}

} // namespace

std::string binPath(const std::string &name) { return std::string(MOODCAM_BIN_DIR) + "/" + name; }

std::string readFile(const std::string &path)
{
	std::ifstream f(path, std::ios::binary);
	std::ostringstream s;
	s << f.rdbuf();
	return s.str();
}

ProcessResult runProcess(const std::vector<std::string> &argv)
{
	char outT[] = "/tmp/moodcam-out-XXXXXX";
	char errT[] = "/tmp/moodcam-err-XXXXXX";
	close(mkstemp(outT));
	close(mkstemp(errT));
	ProcessResult r;
	const int pid = spawn(argv, outT, errT);
	int status = 0;
	while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
	}
	fill(status, r);
	r.out = readFile(outT);
	r.err = readFile(errT);
	unlink(outT);
	unlink(errT);
	return r;
}

Child::Child(const std::vector<std::string> &argv, const std::string &outFile, const std::string &errFile)
	: outFile_(outFile), errFile_(errFile)
{
	pid_ = spawn(argv, outFile, errFile);
}

Child::~Child()
{
	if (pid_ > 0) {
		kill(pid_, SIGKILL);
		int status;
		waitpid(pid_, &status, 0);
	}
}

void Child::signal(int sig)
{
	if (pid_ > 0)
		kill(pid_, sig);
}

bool Child::wait(std::chrono::milliseconds timeout, ProcessResult &result)
{
	const auto deadline = std::chrono::steady_clock::now() + timeout;
	int status = 0;
	for (;;) {
		const pid_t r = waitpid(pid_, &status, WNOHANG);
		if (r == pid_)
			break;
		if (std::chrono::steady_clock::now() >= deadline)
			return false;
		std::this_thread::sleep_for(std::chrono::milliseconds(5));
	}
	pid_ = -1;
	fill(status, result);
	result.out = readFile(outFile_);
	result.err = readFile(errFile_);
	return true;
}

} // namespace moodcam::test
