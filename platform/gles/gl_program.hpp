// Compiling and linking a GLES program, with the driver's log in the error.
#pragma once

#include "core/base/status.hpp"

#include <GLES3/gl3.h>

#include <string>

namespace moodcam {

// Links the two sources (each a whole shader, #version line first) into out on the current
// context. what names the program in errors: "<what> vertex shader does not compile: <log>",
// "<what> program does not link: <log>".
Status linkGlProgram(const std::string &vertex, const std::string &fragment, const std::string &what, GLuint &out);

} // namespace moodcam
