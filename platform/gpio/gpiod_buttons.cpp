// libgpiod v1 buttons: line requests, poll over the event fds, and the initial levels.
#include "platform/gpio/gpiod_buttons.hpp"

#include <gpiod.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace moodcam {

namespace {

constexpr const char *kConsumer = "moodcam";
// Events per read(); more stay queued in the kernel and make the next poll return at once.
constexpr unsigned kEventsPerRead = 16;
// A kernel timestamp this far from now is on another clock, not just read late.
constexpr std::int64_t kMaxEventAgeNs = 10'000'000'000;

std::int64_t monotonicNowNs() noexcept
{
	timespec ts {};
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Kernels before 5.7 stamp v1 line events with CLOCK_REALTIME; those times would sit decades
// ahead of every tick() and stall the machine, so they fall back to the time of reading.
std::int64_t eventTimeNs(const gpiod_line_event &event, std::int64_t nowNs) noexcept
{
	const std::int64_t t = static_cast<std::int64_t>(event.ts.tv_sec) * 1'000'000'000 + event.ts.tv_nsec;
	return t <= nowNs && nowNs - t <= kMaxEventAgeNs ? t : nowNs;
}

Status lineError(const std::string &chip, int line, const char *what, int error)
{
	return unavailable("GPIO chip '" + chip + "' line " + std::to_string(line) + ": " + what + ": " + std::strerror(error));
}

} // namespace

void GpiodButtons::ChipCloser::operator()(gpiod_chip *chip) const noexcept { gpiod_chip_close(chip); }

void GpiodButtons::LineReleaser::operator()(gpiod_line *line) const noexcept { gpiod_line_release(line); }

Result<std::unique_ptr<GpiodButtons>> GpiodButtons::open(const std::string &chip, const std::vector<int> &lines, int ledLine,
							 bool activeLow)
{
	// Argument checks come first so a bad map is reported the same with or without the hardware.
	if (lines.empty() || lines.size() > static_cast<std::size_t>(kMaxButtons))
		return invalidArgument("GPIO chip '" + chip + "': " + std::to_string(lines.size()) + " button lines, must be 1.." +
				       std::to_string(kMaxButtons));
	for (std::size_t i = 0; i < lines.size(); ++i) {
		if (lines[i] < 0)
			return invalidArgument("GPIO chip '" + chip + "' line " + std::to_string(lines[i]) + ": not a line number");
		if (std::find(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(i), lines[i]) !=
		    lines.begin() + static_cast<std::ptrdiff_t>(i))
			return invalidArgument("GPIO chip '" + chip + "' line " + std::to_string(lines[i]) + ": used by two buttons");
		if (lines[i] == ledLine)
			return invalidArgument("GPIO chip '" + chip + "' line " + std::to_string(lines[i]) + ": both a button and the LED");
	}
	if (ledLine < -1)
		return invalidArgument("GPIO chip '" + chip + "' LED line " + std::to_string(ledLine) +
				       ": must be -1 (none) or a line number");

	std::unique_ptr<GpiodButtons> b(new GpiodButtons());
	b->chipName_ = chip;
	errno = 0;
	b->chip_.reset(!chip.empty() && chip[0] == '/' ? gpiod_chip_open(chip.c_str()) : gpiod_chip_open_by_name(chip.c_str()));
	if (!b->chip_) {
		const int error = errno ? errno : ENODEV;
		const std::string message = "GPIO chip '" + chip + "': " + std::strerror(error);
		return error == ENOENT ? notFound(message) : unavailable(message);
	}

	const int bias = activeLow ? GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP : GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
	for (std::size_t i = 0; i < lines.size(); ++i) {
		gpiod_line *line = gpiod_chip_get_line(b->chip_.get(), static_cast<unsigned>(lines[i]));
		if (!line)
			return lineError(chip, lines[i], "no such line", errno);
		if (gpiod_line_request_both_edges_events_flags(line, kConsumer, bias) < 0)
			return lineError(chip, lines[i], "cannot request edge events", errno);
		b->lines_.emplace_back(line);
		b->offsets_.push_back(lines[i]);
		// Read after the request, so an edge in between shows up as an event repeating this
		// level, which the machine ignores, rather than being lost.
		const int value = gpiod_line_get_value(line);
		if (value < 0)
			return lineError(chip, lines[i], "cannot read the level", errno);
		b->initialLevels_[i] = value != 0;
	}

	if (ledLine >= 0) {
		gpiod_line *line = gpiod_chip_get_line(b->chip_.get(), static_cast<unsigned>(ledLine));
		if (!line)
			return lineError(chip, ledLine, "no such LED line", errno);
		if (gpiod_line_request_output(line, kConsumer, 0) < 0)
			return lineError(chip, ledLine, "cannot request the LED as an output", errno);
		b->led_.reset(line);
	}
	return b;
}

GpiodButtons::~GpiodButtons()
{
	// The lines belong to the chip: release them before it closes.
	led_.reset();
	lines_.clear();
	chip_.reset();
}

bool GpiodButtons::waitEvents(int timeoutMs, ButtonPressMachine &machine) noexcept
{
	const int count = lineCount();
	if (!primed_) {
		for (int i = 0; i < count; ++i)
			machine.setLevel(i, initialLevels_[i]);
		primed_ = true;
	}

	std::array<pollfd, kMaxButtons> fds {};
	for (int i = 0; i < count; ++i)
		fds[i] = { gpiod_line_event_get_fd(lines_[i].get()), POLLIN, 0 };
	const int ready = ::poll(fds.data(), static_cast<nfds_t>(count), timeoutMs);
	if (ready < 0) {
		// A signal usually means "stop": return so the caller sees its flag, rather than wait on.
		if (errno == EINTR)
			return true;
		error_.set("GPIO chip '%s': poll: %s", chipName_.c_str(), std::strerror(errno));
		return false;
	}
	if (ready == 0)
		return true;

	bool ok = true;
	for (int i = 0; i < count; ++i) {
		if (fds[i].revents & (POLLERR | POLLHUP | POLLNVAL)) {
			error_.set("GPIO chip '%s' line %d: event fd failed (revents 0x%x)", chipName_.c_str(), offsets_[i],
				   static_cast<unsigned>(fds[i].revents));
			chipGone_ = true;
			ok = false;
			continue;
		}
		if (!(fds[i].revents & POLLIN))
			continue;
		gpiod_line_event events[kEventsPerRead];
		const int got = gpiod_line_event_read_multiple(lines_[i].get(), events, kEventsPerRead);
		if (got < 0) {
			if (errno == EINTR || errno == EAGAIN)
				continue;
			chipGone_ = chipGone_ || errno == ENODEV;
			error_.set("GPIO chip '%s' line %d: reading events: %s", chipName_.c_str(), offsets_[i], std::strerror(errno));
			ok = false;
			continue;
		}
		const std::int64_t nowNs = monotonicNowNs();
		for (int k = 0; k < got; ++k)
			machine.edge(i, events[k].event_type == GPIOD_LINE_EVENT_RISING_EDGE, eventTimeNs(events[k], nowNs));
	}
	return ok;
}

void GpiodButtons::setLed(bool on) noexcept
{
	if (led_)
		gpiod_line_set_value(led_.get(), on ? 1 : 0);
}

} // namespace moodcam
