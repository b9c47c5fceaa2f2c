// spdlog set-up shared by every executable: one stderr logger, named after the tool,
// made the default so that spdlog::info() etc. go there.
#pragma once

#include <string>
#include <string_view>

namespace meshcast::common {

// level: trace|debug|info|warn|error|off (also "warning", "critical").
// Throws std::invalid_argument for any other level.
void setup_logging(const std::string& level, const std::string& name);

bool is_log_level(std::string_view level);

}  // namespace meshcast::common
