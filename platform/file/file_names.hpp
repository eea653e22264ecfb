// What a file name says about its contents: image or video, by extension (any case).
#pragma once

#include <string>

namespace moodcam {

// ".PNG" -> ".png"; "" when there is none.
std::string lowerExtension(const std::string &path);
// Names OpenCV reads as still images (.png, .jpg, .jpeg, .bmp, .ppm, .pgm, .tif, .tiff, .webp).
bool isImagePath(const std::string &path);
// Containers the video sink writes (.mp4, .avi, .mkv, .mov).
bool isVideoPath(const std::string &path);

} // namespace moodcam
