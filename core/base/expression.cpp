// Expression names.
#include "core/base/expression.hpp"

#include <cstring>

namespace moodcam {

namespace {
constexpr const char *kNames[kNumTargetExpressions] = { "neutral", "happy", "sad", "angry", "surprised", "disgusted", "fearful" };
}

const char *expressionName(Expression e) noexcept
{
	const auto i = static_cast<int>(e);
	return i >= 0 && i < kNumTargetExpressions ? kNames[i] : "unknown";
}

bool parseExpression(const char *name, Expression &out) noexcept
{
	for (int i = 0; i < kNumTargetExpressions; ++i) {
		if (std::strcmp(name, kNames[i]) == 0) {
			out = static_cast<Expression>(i);
			return true;
		}
	}
	return false;
}

const char *expressionNameList() noexcept { return "neutral, happy, sad, angry, surprised, disgusted, fearful"; }

} // namespace moodcam
