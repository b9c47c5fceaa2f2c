// meshcast-server: broadcasts meshes over UDP multicast as the carousel of §4.
#include <cstdio>
#include <system_error>

#include "common/logging.hpp"
#include "server/server_config.hpp"
#include "server/server_daemon.hpp"

int main(int argc, char** argv) {
  using namespace meshcast;
  try {
    int exit_code = 0;
    auto command_line = server::parse_command_line(argc, argv, &exit_code);
    if (!command_line) return exit_code;
    const auto config = server::resolve_config(*command_line);
    common::setup_logging(config.log_level, "meshcast-server");
    server::ServerDaemon daemon(*command_line, config);
    return daemon.run();
  } catch (const server::ConfigError& e) {
    std::fprintf(stderr, "meshcast-server: %s\n", e.what());
    return 2;
  } catch (const std::system_error& e) {
    std::fprintf(stderr, "meshcast-server: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshcast-server: fatal: %s\n", e.what());
    return 1;
  }
}
