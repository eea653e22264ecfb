// The --stats JSON object: frame counts, FPS, latency and per-stage median/p99 times.
#pragma once

#include "firmware/frame_loop.hpp"

#include <string>

namespace moodcam {

std::string statsJson(const FrameLoop &loop);

} // namespace moodcam
