// File inputs: a video file, a still image repeated, a folder of images (OpenCV / FFmpeg).
#pragma once

#include "platform/api/camera_source.hpp"

#include <memory>
#include <string>

namespace moodcam {

// Target size 0x0 keeps the input's own size; anything else resizes each frame to it.
struct FileSourceOptions {
	int width = 0;
	int height = 0;
	std::int64_t frames = 0; // still image: how many times (0: endless); others: a limit (0: all)
	double fps = 30.0; // still image and folder: the rate reported to sinks
	FrameFit fit = FrameFit::Crop; // a frame of another shape than width x height
};

std::unique_ptr<CameraSource> makeVideoFileSource(const std::string &path, const FileSourceOptions &options);
std::unique_ptr<CameraSource> makeStillImageSource(const std::string &path, const FileSourceOptions &options);
std::unique_ptr<CameraSource> makeImageFolderSource(const std::string &path, const FileSourceOptions &options);

} // namespace moodcam
