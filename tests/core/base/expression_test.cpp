// Expression names parse back to themselves; anything else is refused.
#include "core/base/expression.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace moodcam;

TEST(Expression, NamesRoundTrip)
{
	for (int i = 0; i < kNumTargetExpressions; ++i) {
		const auto e = static_cast<Expression>(i);
		Expression back = Expression::Neutral;
		ASSERT_TRUE(parseExpression(expressionName(e), back));
		EXPECT_EQ(back, e);
		EXPECT_NE(std::string(expressionNameList()).find(expressionName(e)), std::string::npos);
	}
	Expression e;
	EXPECT_FALSE(parseExpression("Happy", e));
	EXPECT_FALSE(parseExpression("", e));
}
