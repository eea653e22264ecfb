// The button map: short presses follow it, long presses toggle passthrough, bad names are refused.
#include "core/input/button_actions.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace moodcam {
namespace {

ButtonCommand commandFor(const ButtonActions &actions, ButtonEventKind kind, int button)
{
	ButtonCommand c { ButtonActionKind::SetExpression, Expression::Fearful }; // what no test expects
	EXPECT_TRUE(actions.resolve({ kind, button, 0 }, c));
	return c;
}

std::string refusal(const std::vector<std::string> &map)
{
	auto r = ButtonActions::build(map);
	EXPECT_FALSE(r);
	return r ? std::string() : r.status().message();
}

TEST(ButtonActions, ShortPressesFollowTheMap)
{
	const std::vector<std::string> map = { "happy", "next", "passthrough", "neutral" };
	auto r = ButtonActions::build(map);
	ASSERT_TRUE(r) << r.status().message();
	EXPECT_EQ(r->buttonCount(), 4);

	ButtonCommand c = commandFor(*r, ButtonEventKind::ShortPress, 0);
	EXPECT_EQ(c.kind, ButtonActionKind::SetExpression);
	EXPECT_EQ(c.expression, Expression::Happy);
	EXPECT_EQ(commandFor(*r, ButtonEventKind::ShortPress, 1).kind, ButtonActionKind::NextExpression);
	EXPECT_EQ(commandFor(*r, ButtonEventKind::ShortPress, 2).kind, ButtonActionKind::TogglePassthrough);
	c = commandFor(*r, ButtonEventKind::ShortPress, 3);
	EXPECT_EQ(c.kind, ButtonActionKind::SetExpression);
	EXPECT_EQ(c.expression, Expression::Neutral);
}

TEST(ButtonActions, EveryExpressionNameIsAnAction)
{
	for (int i = 0; i < kNumTargetExpressions; ++i) {
		const auto e = static_cast<Expression>(i);
		auto r = ButtonActions::build(std::vector<std::string> { expressionName(e) });
		ASSERT_TRUE(r) << r.status().message();
		const ButtonCommand c = commandFor(*r, ButtonEventKind::ShortPress, 0);
		EXPECT_EQ(c.kind, ButtonActionKind::SetExpression);
		EXPECT_EQ(c.expression, e);
	}
}

TEST(ButtonActions, LongPressOnAnyButtonTogglesPassthrough)
{
	auto r = ButtonActions::build(std::vector<std::string> { "happy", "next", "passthrough" });
	ASSERT_TRUE(r) << r.status().message();
	for (int button = 0; button < 3; ++button)
		EXPECT_EQ(commandFor(*r, ButtonEventKind::LongPress, button).kind, ButtonActionKind::TogglePassthrough) << button;
}

TEST(ButtonActions, ButtonsOutsideTheMapResolveToNothing)
{
	auto r = ButtonActions::build(std::vector<std::string> { "sad", "angry" });
	ASSERT_TRUE(r) << r.status().message();
	ButtonCommand c;
	EXPECT_FALSE(r->resolve({ ButtonEventKind::ShortPress, 2, 0 }, c));
	EXPECT_FALSE(r->resolve({ ButtonEventKind::LongPress, 2, 0 }, c));
	EXPECT_FALSE(r->resolve({ ButtonEventKind::ShortPress, -1, 0 }, c));
	EXPECT_TRUE(r->resolve({ ButtonEventKind::ShortPress, 1, 0 }, c));
}

TEST(ButtonActions, RefusesBadActionsByName)
{
	EXPECT_EQ(refusal({ "happy", "dance" }), "buttons: button 1 action 'dance': unknown action, must be next, passthrough or one of "
						 "neutral, happy, sad, angry, surprised, disgusted, fearful");
	EXPECT_NE(refusal({ "Happy" }).find("button 0 action 'Happy': unknown action"), std::string::npos);
	EXPECT_NE(refusal({ "next", "" }).find("button 1 action '': unknown action"), std::string::npos);
	EXPECT_EQ(refusal({}), "buttons: 0 mapped buttons, must be 1..8");
	EXPECT_EQ(refusal(std::vector<std::string>(9, "next")), "buttons: 9 mapped buttons, must be 1..8");
	EXPECT_TRUE(ButtonActions::build(std::vector<std::string>(8, "next")));
}

TEST(ButtonActions, NextExpressionCyclesThroughAllAndWraps)
{
	EXPECT_EQ(nextExpression(Expression::Neutral), Expression::Happy);
	EXPECT_EQ(nextExpression(Expression::Fearful), Expression::Neutral);
	Expression e = Expression::Sad;
	for (int i = 0; i < kNumTargetExpressions; ++i) {
		e = nextExpression(e);
		if (i + 1 < kNumTargetExpressions) {
			EXPECT_NE(e, Expression::Sad) << "came back after " << i + 1;
		}
	}
	EXPECT_EQ(e, Expression::Sad);
}

} // namespace
} // namespace moodcam
