// Where frames come from: a camera, a video file, a still image, a folder of images, a fake.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/image.hpp"
#include "core/base/status.hpp"

#include <cstdint>
#include <string>

namespace moodcam {

struct SourceInfo {
	int width = 0; // of the frames read() delivers
	int height = 0;
	double fps = 0.0;
	// A live source produces frames whether or not we keep up (a camera); the loop then drops
	// rather than queue. A non-live source (a file) waits for us, and nothing is dropped.
	bool live = false;
	std::int64_t frameCount = -1; // -1: unknown or endless
	std::string description; // "video 'demo.mp4' 1280x720 @30 fps, 150 frames"
};

enum class ReadResult {
	Frame, // dst holds a new frame
	End, // no more frames (end of file, frame limit)
	Timeout, // a live source had nothing in time; try again
	Error, // see lastError(); the loop decides whether to go on
};

class CameraSource
{
public:
	virtual ~CameraSource() = default;

	// Opens the source and fixes the frame shape. May allocate and fail.
	virtual Status open() = 0;
	// Valid after open().
	virtual const SourceInfo &info() const noexcept = 0;
	// Fills dst (of info()'s size, any pixel format) with the next frame, converting as needed.
	virtual ReadResult read(const ImageView &dst) noexcept = 0;
	// When the last frame was taken, on the loop's clock, if the source knows (a sensor
	// timestamp); -1 lets the loop stamp it when read() returns.
	virtual std::int64_t lastTimestampNs() const noexcept { return -1; }
	// Why the last read() returned Error; names the source.
	virtual const char *lastError() const noexcept = 0;
	// Asks a blocked read() to return soon (from another thread). Default: reads never block long.
	virtual void interrupt() noexcept {}
};

} // namespace moodcam
