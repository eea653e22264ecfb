// Button timing: bounces and glitches never press, holds are timed right, odd input is survived.
#include "core/input/button_press.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace moodcam {
namespace {

constexpr std::int64_t ms(std::int64_t v) { return v * 1'000'000; }

// Active-low wiring: these are the electrical levels.
constexpr bool kDown = false;
constexpr bool kUp = true;

ButtonPressMachine machine(int buttons = 1, ButtonPressSettings settings = {})
{
	ButtonPressMachine m;
	EXPECT_TRUE(m.configure(settings, buttons).isOk());
	return m;
}

std::vector<ButtonEvent> drain(ButtonPressMachine &m)
{
	std::vector<ButtonEvent> events;
	ButtonEvent e;
	while (m.poll(e))
		events.push_back(e);
	return events;
}

// `edges` alternating edges 1 ms apart from startMs, the last one at `finalLevel`.
void bounce(ButtonPressMachine &m, int button, bool finalLevel, std::int64_t startMs, int edges)
{
	for (int k = 0; k < edges; ++k) {
		const bool level = ((edges - 1 - k) % 2 == 0) ? finalLevel : !finalLevel;
		m.edge(button, level, ms(startMs + k));
	}
}

void expectEvent(const ButtonEvent &e, ButtonEventKind kind, int button, std::int64_t timestampNs)
{
	EXPECT_EQ(e.kind, kind);
	EXPECT_EQ(e.button, button);
	EXPECT_EQ(e.timestampNs, timestampNs);
}

TEST(ButtonPress, CleanShortPressEmitsOnceTheReleaseIsStable)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(100));
	m.tick(ms(119));
	EXPECT_FALSE(m.isPressed(0));
	m.tick(ms(120));
	EXPECT_TRUE(m.isPressed(0));
	EXPECT_TRUE(drain(m).empty()) << "a press is reported on release";

	m.edge(0, kUp, ms(300));
	m.tick(ms(319));
	EXPECT_TRUE(drain(m).empty());
	m.tick(ms(320));
	EXPECT_FALSE(m.isPressed(0));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(300));
}

TEST(ButtonPress, BounceStormGivesExactlyOnePress)
{
	ButtonPressMachine m = machine();
	bounce(m, 0, kDown, 100, 10);
	m.tick(ms(109 + 19));
	EXPECT_FALSE(m.isPressed(0)) << "debounce runs from the last bounce";
	m.tick(ms(109 + 20));
	EXPECT_TRUE(m.isPressed(0));
	bounce(m, 0, kUp, 400, 10);
	m.tick(ms(600));
	bounce(m, 0, kUp, 601, 3); // stray bounces after the release are no second press
	m.tick(ms(900));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(409));
}

TEST(ButtonPress, GlitchesShorterThanDebounceGiveNothing)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(100));
	m.edge(0, kUp, ms(119));
	m.tick(ms(5000));
	EXPECT_FALSE(m.isPressed(0));
	EXPECT_TRUE(drain(m).empty());
}

TEST(ButtonPress, GlitchDuringAHoldDoesNotSplitThePress)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(0));
	m.tick(ms(100));
	m.edge(0, kUp, ms(300));
	m.edge(0, kDown, ms(310));
	m.tick(ms(400));
	EXPECT_TRUE(m.isPressed(0));
	m.edge(0, kUp, ms(500));
	m.tick(ms(600));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(500));
}

TEST(ButtonPress, LongPressFiresOnceAtTheThresholdAndSuppressesTheShortPress)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(50));
	m.tick(ms(1049));
	EXPECT_TRUE(drain(m).empty());
	m.tick(ms(1050));
	auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::LongPress, 0, ms(1050));
	m.tick(ms(2000));
	m.tick(ms(4000));
	m.edge(0, kUp, ms(4000));
	m.tick(ms(4100));
	EXPECT_TRUE(drain(m).empty());
	EXPECT_FALSE(m.isPressed(0));
}

TEST(ButtonPress, HoldLengthDecidesEvenWithoutTicks)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(0));
	m.edge(0, kUp, ms(999));
	m.edge(0, kDown, ms(2000));
	m.edge(0, kUp, ms(3000));
	m.tick(ms(3100));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 2u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(999));
	expectEvent(events[1], ButtonEventKind::LongPress, 0, ms(3000));
}

TEST(ButtonPress, PendingReleaseShorterThanTheThresholdIsNotALongPress)
{
	// At 1005 the release is still being debounced and might be a bounce, but the hold lasted
	// only 990 ms before it, so no long press may fire.
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(0));
	m.edge(0, kUp, ms(990));
	m.tick(ms(1005));
	EXPECT_TRUE(drain(m).empty());
	m.tick(ms(1010));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(990));
}

TEST(ButtonPress, TwoButtonsInterleaved)
{
	ButtonPressMachine m = machine(2);
	m.edge(0, kDown, ms(0));
	bounce(m, 1, kDown, 5, 6); // last bounce at 10
	m.tick(ms(50));
	EXPECT_TRUE(m.isPressed(0));
	EXPECT_TRUE(m.isPressed(1));
	m.edge(0, kUp, ms(100));
	m.tick(ms(200));
	EXPECT_FALSE(m.isPressed(0));
	EXPECT_TRUE(m.isPressed(1));
	m.edge(0, kDown, ms(300));
	m.tick(ms(500));
	m.edge(0, kUp, ms(700));
	m.tick(ms(800));
	m.tick(ms(1009));
	auto events = drain(m);
	ASSERT_EQ(events.size(), 2u) << "button 1 is not long-pressed before 1010";
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(100));
	expectEvent(events[1], ButtonEventKind::ShortPress, 0, ms(700));
	m.tick(ms(1010));
	m.edge(1, kUp, ms(1600));
	m.tick(ms(1700));
	EXPECT_FALSE(m.isPressed(1));
	events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::LongPress, 1, ms(1010));
}

TEST(ButtonPress, TwoButtonsPressedTogetherBothReport)
{
	ButtonPressMachine m = machine(2);
	m.edge(0, kDown, ms(0));
	m.edge(1, kDown, ms(10));
	m.edge(0, kUp, ms(100));
	m.edge(1, kUp, ms(150));
	m.tick(ms(200));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 2u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(100));
	expectEvent(events[1], ButtonEventKind::ShortPress, 1, ms(150));
}

TEST(ButtonPress, BackwardsTimestampsCountAsNoTimeElapsed)
{
	ButtonPressMachine m = machine();
	m.edge(0, kDown, ms(1000));
	m.edge(0, kUp, ms(500)); // at 1000 again: a zero-length glitch
	m.tick(ms(1100));
	EXPECT_FALSE(m.isPressed(0));
	EXPECT_TRUE(drain(m).empty());

	// A release stamped in the past starts its debounce now, not back then.
	m.edge(0, kDown, ms(1200));
	m.tick(ms(1300));
	m.edge(0, kUp, ms(900));
	m.tick(ms(1310));
	EXPECT_TRUE(m.isPressed(0));
	m.tick(ms(1320));
	EXPECT_FALSE(m.isPressed(0));
	auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(1300));

	m.edge(0, kDown, ms(2000));
	m.tick(ms(0));
	m.tick(INT64_MIN);
	EXPECT_FALSE(m.isPressed(0)) << "a tick back in time must not finish the debounce";
	m.tick(ms(2020));
	EXPECT_TRUE(m.isPressed(0));
	// Nor may it wind the button's clock back for the edges that follow.
	m.tick(ms(0));
	m.edge(0, kUp, ms(1500));
	m.edge(0, kUp, ms(10)); // a repeat from the past changes nothing
	m.tick(ms(2030));
	EXPECT_TRUE(m.isPressed(0));
	m.tick(ms(2040));
	EXPECT_FALSE(m.isPressed(0));
	events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(2020));
}

TEST(ButtonPress, ActiveLevelIsASetting)
{
	ButtonPressSettings high;
	high.activeLow = false;
	ButtonPressMachine m = machine(1, high);
	m.edge(0, true, ms(0));
	m.edge(0, false, ms(200));
	m.tick(ms(300));
	auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(200));

	// The same levels on active-low wiring: the 0 at 200 is the press, and it is never released.
	ButtonPressMachine low = machine(1);
	low.edge(0, true, ms(0));
	low.edge(0, false, ms(200));
	low.tick(ms(1300));
	events = drain(low);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::LongPress, 0, ms(1200));
}

TEST(ButtonPress, ZeroDebounceAcceptsEachEdge)
{
	ButtonPressSettings s;
	s.debounceMs = 0;
	ButtonPressMachine m = machine(1, s);
	m.edge(0, kDown, ms(0));
	EXPECT_TRUE(m.isPressed(0));
	m.edge(0, kUp, ms(1));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(1));
}

TEST(ButtonPress, ButtonHeldAtStartIsNoPress)
{
	ButtonPressMachine m = machine(2);
	m.setLevel(0, kDown);
	m.setLevel(1, kUp);
	EXPECT_TRUE(m.isPressed(0));
	EXPECT_FALSE(m.isPressed(1));
	m.tick(ms(5000));
	m.edge(0, kUp, ms(6000));
	m.tick(ms(6100));
	EXPECT_TRUE(drain(m).empty());
	EXPECT_FALSE(m.isPressed(0));
	m.edge(0, kDown, ms(7000));
	m.edge(0, kUp, ms(7100));
	m.tick(ms(7200));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 0, ms(7100));
}

TEST(ButtonPress, ButtonsOutsideTheCountAreIgnored)
{
	ButtonPressMachine m = machine(2);
	for (int button : { -1, 2, kMaxButtons }) {
		m.edge(button, kDown, ms(0));
		m.edge(button, kUp, ms(100));
		m.setLevel(button, kDown);
		EXPECT_FALSE(m.isPressed(button));
	}
	m.tick(ms(2000));
	EXPECT_TRUE(drain(m).empty());
	EXPECT_FALSE(m.isPressed(0));
	EXPECT_FALSE(m.isPressed(1));
}

TEST(ButtonPress, QueueOverflowDropsTheNewestAndCountsIt)
{
	ButtonPressMachine m = machine();
	const int presses = ButtonPressMachine::kQueueCapacity + 4;
	for (int i = 0; i < presses; ++i) {
		m.edge(0, kDown, ms(100 * i));
		m.edge(0, kUp, ms(100 * i + 50));
	}
	m.tick(ms(100 * presses));
	EXPECT_EQ(m.droppedEvents(), 4);
	const auto events = drain(m);
	ASSERT_EQ(events.size(), static_cast<std::size_t>(ButtonPressMachine::kQueueCapacity));
	for (std::size_t i = 0; i < events.size(); ++i)
		expectEvent(events[i], ButtonEventKind::ShortPress, 0, ms(100 * static_cast<std::int64_t>(i) + 50));

	m.edge(0, kDown, ms(100 * presses));
	m.edge(0, kUp, ms(100 * presses + 50));
	m.tick(ms(100 * presses + 100));
	EXPECT_EQ(drain(m).size(), 1u) << "a drained queue takes events again";
	EXPECT_EQ(m.droppedEvents(), 4);
}

std::string refusal(const ButtonPressSettings &s, int buttons)
{
	ButtonPressMachine m;
	const Status status = m.configure(s, buttons);
	EXPECT_EQ(status.code(), status.isOk() ? StatusCode::Ok : StatusCode::InvalidArgument);
	return status.message();
}

TEST(ButtonPress, ConfigureRefusesOutOfRangeSettingsByName)
{
	ButtonPressSettings s;
	EXPECT_EQ(refusal(s, 1), "");
	EXPECT_EQ(refusal(s, kMaxButtons), "");
	s.debounceMs = -1;
	EXPECT_EQ(refusal(s, 1), "buttons: debounceMs = -1: out of range, must be 0..1000");
	s.debounceMs = 1001;
	s.longPressMs = 5000;
	EXPECT_EQ(refusal(s, 1), "buttons: debounceMs = 1001: out of range, must be 0..1000");
	s.debounceMs = 20;
	s.longPressMs = 20;
	EXPECT_EQ(refusal(s, 1), "buttons: longPressMs = 20: must be longer than debounceMs = 20");
	s.longPressMs = 1000;
	EXPECT_EQ(refusal(s, 0), "buttons: button count 0: out of range, must be 1..8");
	EXPECT_EQ(refusal(s, 9), "buttons: button count 9: out of range, must be 1..8");
}

TEST(ButtonPress, RefusedConfigureKeepsTheWorkingOne)
{
	ButtonPressMachine m = machine(2);
	ButtonPressSettings bad;
	bad.debounceMs = -5;
	EXPECT_FALSE(m.configure(bad, 2).isOk());
	EXPECT_FALSE(m.configure({}, 0).isOk());
	EXPECT_EQ(m.buttonCount(), 2);
	m.edge(1, kDown, ms(0));
	m.edge(1, kUp, ms(100));
	m.tick(ms(200));
	const auto events = drain(m);
	ASSERT_EQ(events.size(), 1u);
	expectEvent(events[0], ButtonEventKind::ShortPress, 1, ms(100));
}

} // namespace
} // namespace moodcam
