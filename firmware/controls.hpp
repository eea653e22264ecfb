// What the buttons control (target expression, passthrough) and the camera's state; any thread.
#pragma once

#include "core/base/expression.hpp"

#include <atomic>

namespace moodcam {

struct Controls {
	std::atomic<Expression> target { Expression::Neutral };
	std::atomic<bool> passthrough { false };
	std::atomic<bool> cameraLost { false }; // set by the camera source while it shows the card
};

} // namespace moodcam
