// File outputs: a video file (OpenCV / FFmpeg), a PNG sequence.
#pragma once

#include "platform/api/video_sink.hpp"

#include <memory>
#include <string>

namespace moodcam {

// fourcc: four characters ("mp4v", "MJPG", "avc1", "FFV1").
std::unique_ptr<VideoSink> makeVideoFileSink(const std::string &path, const std::string &fourcc);
// pattern: a printf pattern with one integer conversion ("out/frame_%06d.png"), or a folder
// ("out/"), which means "out/frame_%06d.png". Numbers start at 0.
std::unique_ptr<VideoSink> makePngSequenceSink(const std::string &pattern);

} // namespace moodcam
