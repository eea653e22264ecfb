// Button map parsing and press resolution.
#include "core/input/button_actions.hpp"

namespace moodcam {

Result<ButtonActions> ButtonActions::build(std::span<const std::string> actions)
{
	if (actions.empty() || actions.size() > static_cast<std::size_t>(kMaxButtons))
		return invalidArgument("buttons: " + std::to_string(actions.size()) + " mapped buttons, must be 1.." +
				       std::to_string(kMaxButtons));
	ButtonActions map;
	for (std::size_t i = 0; i < actions.size(); ++i) {
		ButtonCommand &c = map.shortPress_[i];
		if (actions[i] == "next") {
			c.kind = ButtonActionKind::NextExpression;
		} else if (actions[i] == "passthrough") {
			c.kind = ButtonActionKind::TogglePassthrough;
		} else if (parseExpression(actions[i].c_str(), c.expression)) {
			c.kind = ButtonActionKind::SetExpression;
		} else {
			return invalidArgument("buttons: button " + std::to_string(i) + " action '" + actions[i] +
					       "': unknown action, must be next, passthrough or one of " + expressionNameList());
		}
	}
	map.count_ = static_cast<int>(actions.size());
	return map;
}

bool ButtonActions::resolve(const ButtonEvent &event, ButtonCommand &out) const noexcept
{
	if (event.button < 0 || event.button >= count_)
		return false;
	out = event.kind == ButtonEventKind::LongPress ? ButtonCommand { ButtonActionKind::TogglePassthrough, Expression::Neutral }
						       : shortPress_[event.button];
	return true;
}

Expression nextExpression(Expression current) noexcept
{
	return static_cast<Expression>((static_cast<int>(current) + 1) % kNumTargetExpressions);
}

} // namespace moodcam
