// sd_notify for Type=notify services, never blocking the caller: readiness,
// status lines and watchdog pings. Outside systemd (no NOTIFY_SOCKET) all are no-ops.
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace meshcast::common {

void notify_ready();
void notify_reloading();
void notify_stopping();
void notify_status(const std::string& status);
void notify_watchdog();
// Start-up (or stop) may take `more` beyond its timeout, counted from now (systemd >= 236).
void notify_extend_timeout(std::chrono::microseconds more);

// The watchdog interval the service manager asked for (WatchdogSec=), if any;
// ping at half of it.
std::optional<std::chrono::microseconds> watchdog_interval();

}  // namespace meshcast::common
