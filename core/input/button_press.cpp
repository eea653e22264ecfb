// The button state machine: debounce by stability time, then time the debounced hold.
#include "core/input/button_press.hpp"

#include <string>

namespace moodcam {

namespace {

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr int kMaxDebounceMs = 1000;

// Time from `from` to `to`, 0 if `to` is earlier. Unsigned so that timestamps far apart cannot overflow.
std::uint64_t elapsedNs(std::int64_t from, std::int64_t to) noexcept
{
	return to > from ? static_cast<std::uint64_t>(to) - static_cast<std::uint64_t>(from) : 0;
}

} // namespace

Status ButtonPressMachine::configure(const ButtonPressSettings &settings, int buttonCount)
{
	if (settings.debounceMs < 0 || settings.debounceMs > kMaxDebounceMs)
		return invalidArgument("buttons: debounceMs = " + std::to_string(settings.debounceMs) + ": out of range, must be 0.." +
				       std::to_string(kMaxDebounceMs));
	if (settings.longPressMs <= settings.debounceMs)
		return invalidArgument("buttons: longPressMs = " + std::to_string(settings.longPressMs) +
				       ": must be longer than debounceMs = " + std::to_string(settings.debounceMs));
	if (buttonCount < 1 || buttonCount > kMaxButtons)
		return invalidArgument("buttons: button count " + std::to_string(buttonCount) + ": out of range, must be 1.." +
				       std::to_string(kMaxButtons));

	debounceNs_ = static_cast<std::uint64_t>(settings.debounceMs) * kNsPerMs;
	longPressNs_ = static_cast<std::uint64_t>(settings.longPressMs) * kNsPerMs;
	activeLow_ = settings.activeLow;
	buttonCount_ = buttonCount;
	buttons_ = {};
	head_ = 0;
	queued_ = 0;
	dropped_ = 0;
	return Status::ok();
}

void ButtonPressMachine::setLevel(int button, bool level) noexcept
{
	if (button < 0 || button >= buttonCount_)
		return;
	Button &b = buttons_[button];
	b.raw = b.stable = level != activeLow_;
	b.consumed = b.stable;
}

void ButtonPressMachine::edge(int button, bool level, std::int64_t timestampNs) noexcept
{
	if (button < 0 || button >= buttonCount_)
		return;
	Button &b = buttons_[button];
	const std::int64_t t = timestampNs > b.lastNs ? timestampNs : b.lastNs;
	b.lastNs = t;
	// Settle what was pending before this edge, so a level that was already stable is not
	// mistaken for a bounce of the new one.
	advance(b, button, t);
	const bool pressed = level != activeLow_;
	if (pressed == b.raw)
		return;
	b.raw = pressed;
	b.rawSinceNs = t;
	// With no debounce the change counts at once.
	advance(b, button, t);
}

void ButtonPressMachine::tick(std::int64_t nowNs) noexcept
{
	for (int i = 0; i < buttonCount_; ++i) {
		Button &b = buttons_[i];
		if (nowNs > b.lastNs)
			b.lastNs = nowNs;
		advance(b, i, b.lastNs);
	}
}

void ButtonPressMachine::advance(Button &b, int button, std::int64_t nowNs) noexcept
{
	if (b.raw != b.stable && elapsedNs(b.rawSinceNs, nowNs) >= debounceNs_) {
		b.stable = b.raw;
		if (b.stable) {
			// The hold is timed from the raw change, not from when debouncing let it through.
			b.pressStartNs = b.rawSinceNs;
			b.consumed = false;
		} else if (!b.consumed) {
			// Short for sure: a hold that reached longPressMs fired below, at the latest in the
			// advance() that edge() runs before taking the release.
			push(ButtonEventKind::ShortPress, button, b.rawSinceNs);
		}
	}
	if (b.stable && !b.consumed) {
		// While a release is still being debounced it may be a bounce; the hold is only known
		// to have lasted until the release began.
		const std::int64_t heldUntilNs = b.raw == b.stable ? nowNs : b.rawSinceNs;
		if (elapsedNs(b.pressStartNs, heldUntilNs) >= longPressNs_) {
			b.consumed = true;
			push(ButtonEventKind::LongPress, button, b.pressStartNs + static_cast<std::int64_t>(longPressNs_));
		}
	}
}

void ButtonPressMachine::push(ButtonEventKind kind, int button, std::int64_t timestampNs) noexcept
{
	if (queued_ == kQueueCapacity) {
		++dropped_;
		return;
	}
	queue_[(head_ + queued_) % kQueueCapacity] = { kind, button, timestampNs };
	++queued_;
}

bool ButtonPressMachine::poll(ButtonEvent &out) noexcept
{
	if (queued_ == 0)
		return false;
	out = queue_[head_];
	head_ = (head_ + 1) % kQueueCapacity;
	--queued_;
	return true;
}

bool ButtonPressMachine::isPressed(int button) const noexcept { return button >= 0 && button < buttonCount_ && buttons_[button].stable; }

} // namespace moodcam
