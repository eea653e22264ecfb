// Where frames go: a V4L2 loopback, HDMI, a video file, a PNG sequence, nowhere.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/image.hpp"
#include "core/base/status.hpp"

#include <string>

namespace moodcam {

struct SinkFormat {
	int width = 0;
	int height = 0;
	double fps = 30.0;
};

class VideoSink
{
public:
	virtual ~VideoSink() = default;

	// Opens the output for frames of this shape. May allocate and fail.
	virtual Status open(const SinkFormat &format) = 0;
	// Writes one frame (any pixel format the sink can convert from). False: see lastError().
	virtual bool write(const ImageView &frame) noexcept = 0;
	virtual const char *lastError() const noexcept = 0;
	// Flushes and finalises (a video file's index). Safe to call twice.
	virtual Status close() = 0;
	// The same after a run that failed: a file output keeps a file that was there before as it
	// was, rather than replace it with the failed run's part (a new file keeps what was written).
	virtual Status closeAfterFailure() { return close(); }
	virtual std::string description() const = 0;
	// What the output did over the run, for the log when it closes (e.g. a display's dropped
	// frames); empty when there is nothing to say beyond the frames written.
	virtual std::string summary() const { return {}; }
};

} // namespace moodcam
