// What the buttons control: the target expression and passthrough; read from any thread.
#pragma once

#include "core/base/expression.hpp"

#include <atomic>

namespace moodcam {

struct Controls {
	std::atomic<Expression> target { Expression::Neutral };
	std::atomic<bool> passthrough { false };
};

} // namespace moodcam
