// HealthLog into the systemd journal as structured records (MOODCAM_* fields).
#pragma once

#include "platform/api/health_log.hpp"

#include <memory>

namespace moodcam {

// Null when there is no journald socket (/run/systemd/journal/socket).
std::unique_ptr<HealthLog> makeJournalHealthLog();

} // namespace moodcam
