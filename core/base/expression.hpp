// The target expressions the box can show.
#pragma once

#include <cstdint>

namespace moodcam {

enum class Expression : std::uint8_t {
	Neutral,
	Happy,
	Sad,
	Angry,
	Surprised,
	Disgusted,
	Fearful,
};

inline constexpr int kNumTargetExpressions = 7;

const char *expressionName(Expression e) noexcept;
// Parses the lower-case name ("happy"); false for anything else.
bool parseExpression(const char *name, Expression &out) noexcept;
// "neutral, happy, sad, ..." for messages.
const char *expressionNameList() noexcept;

} // namespace moodcam
