// The box's buttons: a thread that turns GPIO edges into expression changes and passthrough toggles.
#pragma once

#include "core/base/status.hpp"
#include "firmware/config.hpp"
#include "firmware/controls.hpp"

#include <atomic>
#include <memory>
#include <thread>

namespace moodcam {

class ButtonControl
{
public:
	~ButtonControl();
	// Opens the chip and lines of cfg and starts the thread. An error names the chip or line;
	// the caller decides whether the box goes on without buttons.
	static Result<std::unique_ptr<ButtonControl>> start(const ButtonsConfig &cfg, Controls &controls);
	void stop() noexcept;

private:
	ButtonControl() = default;
	struct Impl;
	std::unique_ptr<Impl> impl_;
	std::thread thread_;
	std::atomic<bool> stop_ { false };
};

} // namespace moodcam
