// meshcast-server: broadcasts meshes over UDP multicast as the carousel of §4.
#include <cstdio>
#include <string>
#include <system_error>

#include <asio/io_context.hpp>

#include "client/lossless_check.hpp"
#include "common/logging.hpp"
#include "common/multicast.hpp"
#include "common/tool_main.hpp"
#include "server/channel.hpp"
#include "server/server_config.hpp"
#include "server/server_daemon.hpp"

namespace {

// --check: the daemon's start-up short of sending (every model loaded or prepared, every
// socket opened, so a bad interface or source shows), then one line on what it would send.
int check(const meshcast::server::ServerConfig& config) {
  using namespace meshcast;
  asio::io_context io;
  std::string line;
  for (const auto& channel : config.channels) {
    const auto broadcast = server::prepare_broadcast(channel, nullptr, client::check_lossless);
    common::open_sender(io, channel.group, channel.sender);
    line += (line.empty() ? "" : "; ") + server::check_line(channel, broadcast);
  }
  std::printf("meshcast-server: check passed, would send %zu channel%s: %s\n", config.channels.size(),
              config.channels.size() == 1 ? "" : "s", line.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace meshcast;
  // A socket error here is a bad --group, --interface or --source: the user's to fix.
  return common::run_tool<server::ConfigError, std::system_error>("meshcast-server", [&] {
    int exit_code = 0;
    auto command_line = server::parse_command_line(argc, argv, &exit_code);
    if (!command_line) return exit_code;
    // Before the config loads, which can warn (a secret key others can read): to stderr, at
    // the command line's level. --check logs warnings only, since its report is one line.
    const auto level = command_line->settings.find("log-level");
    const bool level_given = level != command_line->settings.end() && common::is_log_level(level->second);
    common::setup_logging(command_line->check ? "warn" : level_given ? level->second : "info", "meshcast-server");
    const auto config = server::resolve_config(*command_line);
    if (command_line->check) return check(config);
    common::setup_logging(config.log_level, "meshcast-server");
    server::ServerDaemon daemon(*command_line, config, client::check_lossless);
    return daemon.run();
  });
}
