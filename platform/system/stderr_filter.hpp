// Our lines on stderr, and only ours: the libraries (FFmpeg, libpng, OpenCV) write their own
// complaints to the same descriptor, before our one line that says what went wrong. While a
// StderrFilter lives, fd 2 is a pipe read by a thread of its own: lines that start with
// "moodcam" go on to the real stderr as they are, the others only when asked for (the debug log
// level), marked as the library's.
#pragma once

#include <atomic>
#include <thread>

namespace moodcam {

class StderrFilter
{
public:
	StderrFilter(); // starts filtering (nothing happens when the pipe cannot be made)
	~StderrFilter(); // everything written before is passed on; fd 2 is the real stderr again
	StderrFilter(const StderrFilter &) = delete;
	StderrFilter &operator=(const StderrFilter &) = delete;

	// Whether the libraries' lines are shown ("moodcam: debug: library: …").
	void showLibraryLines(bool show) noexcept { show_.store(show); }

private:
	void forward() noexcept;

	int real_ = -1, read_ = -1;
	std::atomic<bool> show_ { false };
	std::thread thread_;
};

} // namespace moodcam
