// Debounce and press timing for GPIO buttons: raw edges with timestamps in, short and long presses out.
#pragma once

#include "core/base/status.hpp"

#include <array>
#include <cstdint>

namespace moodcam {

inline constexpr int kMaxButtons = 8;

struct ButtonPressSettings {
	// A raw level counts once it has held this long; libgpiod 1.6 has no kernel debounce.
	int debounceMs = 20;
	// A press held this long is a long press instead of a short one.
	int longPressMs = 1000;
	// Buttons pulled up and shorted to ground read 0 when pressed.
	bool activeLow = true;
};

enum class ButtonEventKind : std::uint8_t {
	ShortPress, // released before longPressMs
	LongPress, // held for longPressMs; the release that follows is silent
};

struct ButtonEvent {
	ButtonEventKind kind = ButtonEventKind::ShortPress;
	int button = 0;
	// ShortPress: when the release began; LongPress: when the hold reached longPressMs.
	std::int64_t timestampNs = 0;
};

// One state machine for up to kMaxButtons buttons, fed from one thread. Edge timestamps and tick()
// times must come from the same monotonic clock; a time earlier than one already seen for a button
// counts as no time elapsed, so reordered or stepped-back timestamps cannot fire or lose a press.
class ButtonPressMachine
{
public:
	// Events that wait for poll(); more are dropped (the newest) and counted.
	static constexpr int kQueueCapacity = 16;

	// Checks the settings and resets every button to released. On failure the previous
	// configuration stays.
	[[nodiscard]] Status configure(const ButtonPressSettings &settings, int buttonCount);

	// The level read when the lines were opened, taken as already stable. A button held at
	// start is no press: its release is silent, so a stuck button or a finger on it at boot
	// does not toggle anything.
	void setLevel(int button, bool level) noexcept;
	// A raw level change at timestampNs. Levels are electrical (before activeLow); repeating
	// the current level is harmless. Buttons outside the configured count are ignored.
	void edge(int button, bool level, std::int64_t timestampNs) noexcept;
	// Lets time pass without an edge: accepts levels that have become stable and fires long
	// presses that have reached their threshold.
	void tick(std::int64_t nowNs) noexcept;

	// Pops the oldest queued event; false when there is none.
	bool poll(ButtonEvent &out) noexcept;
	std::int64_t droppedEvents() const noexcept { return dropped_; }

	int buttonCount() const noexcept { return buttonCount_; }
	// The debounced state; false outside the configured count.
	bool isPressed(int button) const noexcept;

private:
	struct Button {
		bool raw = false; // latest raw level, as pressed / released
		bool stable = false; // the debounced level
		bool consumed = false; // this hold has fired its long press or began before we looked
		std::int64_t rawSinceNs = 0; // when raw last changed
		std::int64_t pressStartNs = 0; // when the raw change to the held press began
		std::int64_t lastNs = INT64_MIN;
	};

	void advance(Button &b, int button, std::int64_t nowNs) noexcept;
	void push(ButtonEventKind kind, int button, std::int64_t timestampNs) noexcept;

	std::uint64_t debounceNs_ = 20'000'000;
	std::uint64_t longPressNs_ = 1'000'000'000;
	bool activeLow_ = true;
	int buttonCount_ = 0;
	std::array<Button, kMaxButtons> buttons_ {};

	std::array<ButtonEvent, kQueueCapacity> queue_ {};
	int head_ = 0;
	int queued_ = 0;
	std::int64_t dropped_ = 0;
};

} // namespace moodcam
