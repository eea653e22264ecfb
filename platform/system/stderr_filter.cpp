// The stderr pipe and its forwarding thread (stderr_filter.hpp).
#include "platform/system/stderr_filter.hpp"

#include "platform/system/errno_text.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

namespace moodcam {

namespace {

void writeAll(int fd, const char *data, std::size_t size) noexcept
{
	while (size > 0) {
		const ssize_t n = retryOnEintr([&] { return ::write(fd, data, size); });
		if (n <= 0)
			return;
		data += n;
		size -= static_cast<std::size_t>(n);
	}
}

} // namespace

StderrFilter::StderrFilter()
{
	int fds[2];
	std::fflush(stderr);
	real_ = ::fcntl(STDERR_FILENO, F_DUPFD_CLOEXEC, 3);
	if (real_ < 0 || ::pipe2(fds, O_CLOEXEC) != 0) {
		if (real_ >= 0)
			::close(real_);
		real_ = -1;
		return;
	}
	if (::dup2(fds[1], STDERR_FILENO) < 0) {
		::close(fds[0]);
		::close(fds[1]);
		::close(real_);
		real_ = -1;
		return;
	}
	::close(fds[1]); // fd 2 is the only writing end: restoring it ends the stream
	read_ = fds[0];
	try {
		thread_ = std::thread([this] { forward(); });
	} catch (...) {
		::dup2(real_, STDERR_FILENO);
		::close(read_);
		::close(real_);
		read_ = real_ = -1;
	}
}

StderrFilter::~StderrFilter()
{
	if (real_ < 0)
		return;
	std::fflush(stderr);
	::dup2(real_, STDERR_FILENO); // the pipe's last writing end closes: the thread sees its end
	thread_.join();
	::close(read_);
	::close(real_);
}

void StderrFilter::forward() noexcept
{
	static constexpr char kOurs[] = "moodcam";
	static constexpr char kTheirs[] = "moodcam: debug: library: ";
	char line[4096];
	std::size_t used = 0;
	bool cut = false; // the rest of a line longer than the buffer
	const auto flush = [&](bool complete) {
		if (used > 0 && !cut) {
			const bool ours = used >= sizeof(kOurs) - 1 && std::memcmp(line, kOurs, sizeof(kOurs) - 1) == 0;
			if (ours || show_.load()) {
				if (!ours)
					writeAll(real_, kTheirs, sizeof(kTheirs) - 1);
				writeAll(real_, line, used);
				if (!complete)
					writeAll(real_, "\n", 1);
			}
		}
		cut = !complete && used == sizeof(line);
		used = 0;
	};
	char chunk[1024];
	for (;;) {
		const ssize_t n = retryOnEintr([&] { return ::read(read_, chunk, sizeof(chunk)); });
		if (n <= 0)
			break;
		for (ssize_t i = 0; i < n; ++i) {
			line[used++] = chunk[i];
			if (chunk[i] == '\n') {
				flush(true);
				cut = false;
			} else if (used == sizeof(line)) {
				flush(false);
			}
		}
	}
	flush(false);
}

} // namespace moodcam
