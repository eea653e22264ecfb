// GPIO buttons (and an optional status LED) through libgpiod 1.6: kernel edge events into a ButtonPressMachine.
#pragma once

#include "core/base/error_text.hpp"
#include "core/base/status.hpp"
#include "core/input/button_press.hpp"

#include <array>
#include <memory>
#include <string>
#include <vector>

struct gpiod_chip;
struct gpiod_line;

namespace moodcam {

class GpiodButtons
{
public:
	// Requests both-edge events on each button line (pulled up for active-low buttons, down
	// otherwise) and ledLine (-1: none) as an output, low (off). Button i of the machine is lines[i].
	// chip is a name under /dev ("gpiochip0") or a path. Failures name the chip, the line and the
	// errno text: "GPIO chip 'gpiochip0': No such file or directory".
	static Result<std::unique_ptr<GpiodButtons>> open(const std::string &chip, const std::vector<int> &lines, int ledLine,
							  bool activeLow = true);
	~GpiodButtons();
	GpiodButtons(const GpiodButtons &) = delete;
	GpiodButtons &operator=(const GpiodButtons &) = delete;

	// Waits up to timeoutMs for edges on any button and feeds them to the machine with the
	// kernel's timestamps, on CLOCK_MONOTONIC, the clock the caller's tick() must use too. The
	// first call first gives the machine the levels read at open(). Returns false when poll or
	// a read failed (lastError() says which); a timeout or a signal is not a failure.
	bool waitEvents(int timeoutMs, ButtonPressMachine &machine) noexcept;
	// Best effort: an LED that cannot be set is not worth stopping for. No-op without an LED.
	void setLed(bool on) noexcept;

	int lineCount() const noexcept { return static_cast<int>(lines_.size()); }
	const char *lastError() const noexcept { return error_.c_str(); }
	// The chip went away under its requested lines (unbound, unplugged, a simulator removed):
	// their event fds only ever report an error from then on.
	bool chipGone() const noexcept { return chipGone_; }

private:
	struct ChipCloser {
		void operator()(gpiod_chip *chip) const noexcept;
	};
	struct LineReleaser {
		void operator()(gpiod_line *line) const noexcept;
	};
	using ChipHandle = std::unique_ptr<gpiod_chip, ChipCloser>;
	using LineHandle = std::unique_ptr<gpiod_line, LineReleaser>;

	GpiodButtons() = default;

	std::string chipName_;
	// The lines belong to the chip; the destructor releases them before closing it.
	ChipHandle chip_;
	std::vector<LineHandle> lines_;
	std::vector<int> offsets_;
	LineHandle led_;
	bool chipGone_ = false;
	std::array<bool, kMaxButtons> initialLevels_ {};
	bool primed_ = false;
	ErrorText error_;
};

} // namespace moodcam
