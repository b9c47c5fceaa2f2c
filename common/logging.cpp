#include "common/logging.hpp"

#include <stdexcept>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace meshcast::common {
namespace {

bool to_level(std::string_view text, spdlog::level::level_enum* out) {
  struct Named {
    std::string_view name;
    spdlog::level::level_enum level;
  };
  static constexpr Named levels[] = {
      {"trace", spdlog::level::trace}, {"debug", spdlog::level::debug},  {"info", spdlog::level::info},
      {"warn", spdlog::level::warn},   {"warning", spdlog::level::warn}, {"error", spdlog::level::err},
      {"critical", spdlog::level::critical}, {"off", spdlog::level::off},
  };
  for (const auto& named : levels) {
    if (named.name == text) {
      *out = named.level;
      return true;
    }
  }
  return false;
}

}  // namespace

bool is_log_level(std::string_view level) {
  spdlog::level::level_enum ignored{};
  return to_level(level, &ignored);
}

void setup_logging(const std::string& level, const std::string& name) {
  spdlog::level::level_enum parsed{};
  if (!to_level(level, &parsed)) throw std::invalid_argument("unknown log level: " + level);
  auto logger = spdlog::get(name);
  if (!logger) logger = spdlog::stderr_color_mt(name);
  logger->set_level(parsed);
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %n %^%l%$: %v");
  // Warnings reach journald/stderr at once; info lines may wait for the next flush.
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
  spdlog::set_level(parsed);
}

}  // namespace meshcast::common
