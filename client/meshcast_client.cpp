// meshcast-client: joins a meshcast group at any moment, rebuilds the model as the
// vertices arrive, and writes snapshots (on events, periodically, on SIGUSR1 and on exit).
#include <cstdio>
#include <system_error>

#include "client/client_daemon.hpp"
#include "common/logging.hpp"

int main(int argc, char** argv) {
  using namespace meshcast;
  try {
    int exit_code = 0;
    const auto options = client::parse_command_line(argc, argv, &exit_code);
    if (!options) return exit_code;
    common::setup_logging(options->log_level, "meshcast-client");
    return client::run_client(*options);
  } catch (const client::UsageError& e) {
    std::fprintf(stderr, "meshcast-client: %s\n", e.what());
    return 2;
  } catch (const std::system_error& e) {
    std::fprintf(stderr, "meshcast-client: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshcast-client: fatal: %s\n", e.what());
    return 1;
  }
}
