// What a button press asks the box to do, resolved from the config's button map.
#pragma once

#include "core/base/expression.hpp"
#include "core/base/status.hpp"
#include "core/input/button_press.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace moodcam {

// Not named ButtonAction: firmware/config.hpp already uses that for a map entry { line, action }.
enum class ButtonActionKind : std::uint8_t {
	SetExpression,
	NextExpression,
	TogglePassthrough,
};

struct ButtonCommand {
	ButtonActionKind kind = ButtonActionKind::TogglePassthrough;
	Expression expression = Expression::Neutral; // SetExpression only
};

// A short press on button i does what actions[i] names; a long press on any button toggles
// passthrough, so the effect can always be switched off whatever the map says.
class ButtonActions
{
public:
	// actions[i] belongs to button i of the press machine (the order the lines were opened in):
	// an expression name, "next" or "passthrough".
	static Result<ButtonActions> build(std::span<const std::string> actions);

	int buttonCount() const noexcept { return count_; }
	// False for a button the map does not have.
	bool resolve(const ButtonEvent &event, ButtonCommand &out) const noexcept;

private:
	std::array<ButtonCommand, kMaxButtons> shortPress_ {};
	int count_ = 0;
};

// The expression "next" moves to: the following one, wrapping after the last.
Expression nextExpression(Expression current) noexcept;

} // namespace moodcam
