// Button thread: GPIO edges → debounced presses → expression / passthrough, with the status LED.
#include "firmware/button_control.hpp"

#include "core/input/button_actions.hpp"
#include "core/input/button_press.hpp"
#if MOODCAM_HAVE_GPIOD
#include "platform/gpio/gpiod_buttons.hpp"
#endif

#include <chrono>
#include <cstdio>

namespace moodcam {

struct ButtonControl::Impl {
#if MOODCAM_HAVE_GPIOD
	std::unique_ptr<GpiodButtons> gpio;
#endif
	ButtonPressMachine machine;
	ButtonActions actions;
	Controls *controls = nullptr;
};

ButtonControl::~ButtonControl() { stop(); }

void ButtonControl::stop() noexcept
{
	stop_.store(true);
	if (thread_.joinable())
		thread_.join();
}

Result<std::unique_ptr<ButtonControl>> ButtonControl::start(const ButtonsConfig &cfg, Controls &controls)
{
#if MOODCAM_HAVE_GPIOD
	std::vector<int> lines;
	std::vector<std::string> names;
	for (const ButtonAction &b : cfg.map) {
		lines.push_back(b.line);
		names.push_back(b.action);
	}
	auto actions = ButtonActions::build(names);
	if (!actions)
		return actions.status();
	std::unique_ptr<ButtonControl> c(new ButtonControl());
	c->impl_ = std::make_unique<Impl>();
	Impl &m = *c->impl_;
	m.actions = std::move(*actions);
	m.controls = &controls;
	MOODCAM_TRY(m.machine.configure({ cfg.debounceMs, cfg.longPressMs, true }, static_cast<int>(lines.size())));
	auto gpio = GpiodButtons::open(cfg.chip, lines, cfg.ledLine);
	if (!gpio)
		return gpio.status();
	m.gpio = std::move(*gpio);
	m.gpio->setLed(!controls.passthrough.load());
	ButtonControl *self = c.get();
	c->thread_ = std::thread([self] {
		Impl &m = *self->impl_;
		while (!self->stop_.load()) {
			if (!m.gpio->waitEvents(50, m.machine)) {
				// A chip that is gone does not come back under the same lines: said once, then the
				// buttons are off and the frames go on without them.
				if (m.gpio->chipGone()) {
					std::fprintf(stderr, "moodcam: warning: buttons off: %s: the chip is gone\n", m.gpio->lastError());
					return;
				}
				std::fprintf(stderr, "moodcam: warning: buttons: %s\n", m.gpio->lastError());
				std::this_thread::sleep_for(std::chrono::milliseconds(500));
			}
			const auto now =
				std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
					.count();
			m.machine.tick(now);
			ButtonEvent e;
			while (m.machine.poll(e)) {
				ButtonCommand cmd;
				if (!m.actions.resolve(e, cmd))
					continue;
				Controls &ctl = *m.controls;
				switch (cmd.kind) {
				case ButtonActionKind::SetExpression:
					ctl.target.store(cmd.expression);
					break;
				case ButtonActionKind::NextExpression:
					ctl.target.store(nextExpression(ctl.target.load()));
					break;
				case ButtonActionKind::TogglePassthrough:
					ctl.passthrough.store(!ctl.passthrough.load());
					break;
				}
				m.gpio->setLed(!ctl.passthrough.load());
				std::fprintf(stderr, "moodcam: button %d: expression %s%s\n", e.button, expressionName(ctl.target.load()),
					     ctl.passthrough.load() ? ", passthrough" : "");
			}
		}
		m.gpio->setLed(false);
	});
	return c;
#else
	(void)cfg, (void)controls;
	return unavailable("buttons: this build has no libgpiod (MOODCAM_WITH_GPIOD)");
#endif
}

} // namespace moodcam
