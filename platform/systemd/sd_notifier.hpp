// ServiceNotifier over libsystemd's sd_notify: only when NOTIFY_SOCKET says a manager listens.
#pragma once

#include "platform/api/service_notifier.hpp"

#include <memory>

namespace moodcam {

// Null when there is no NOTIFY_SOCKET (not started by systemd as Type=notify).
std::unique_ptr<ServiceNotifier> makeSdNotifier();

} // namespace moodcam
