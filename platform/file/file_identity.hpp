// Whether an output would write over the input it reads: files compared by device and inode, so a
// hard link or a symbolic link to the input counts as the input.
#pragma once

#include "core/base/status.hpp"

#include <string>

namespace moodcam {

// input: a file or a folder of images (anything else, such as a camera, reads no file).
// output: a file, a folder of frames ("out/") or a frame pattern ("out/frame_%06d.png").
// what: how the message names the output ("output", "trace").
// An error naming both when the output is the input, is a file the input reads, or is a frame
// pattern inside the input folder.
Status checkOutputIsNotInput(const std::string &input, const std::string &output, const char *what);

// Whether name is what a frame pattern's file part ("frame_%06d.png") formats a number to.
bool matchesFramePattern(const std::string &name, const std::string &pattern);

} // namespace moodcam
