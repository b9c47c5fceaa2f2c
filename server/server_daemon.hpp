// meshcast-server's process shell: channels on one io_context, signals (TERM/INT stop,
// HUP reloads config and models), sd_notify readiness, status and watchdog.
#pragma once

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>

#include "common/repeated_failure.hpp"
#include "server/channel.hpp"
#include "server/server_config.hpp"

namespace meshcast::server {

class ServerDaemon {
 public:
  // Loads every model and opens every socket; throws ConfigError or std::system_error
  // (one line each) if any fails, before anything is sent. SIGTERM or SIGINT meanwhile
  // stops it early, and run() then returns at once. `check` checks a mesh's decomposition
  // (meshcast-server passes the client's simulated lossless rebuild).
  ServerDaemon(CommandLine command_line, const ServerConfig& config, LosslessCheck check = {});
  ~ServerDaemon();

  // Sends until SIGTERM or SIGINT, or until every channel has sent its --cycles; returns
  // the exit code.
  int run();

 private:
  std::vector<Broadcast> prepare_models(const ServerConfig& config);
  void wait_while_preparing();
  void extend_start_timeout();
  std::unique_ptr<Channel> open_channel(const ChannelConfig& config, Broadcast broadcast);
  void on_channel_finished();
  void stop(const std::string& why);
  void do_signal();
  void start_reload();
  void apply(ServerConfig config, std::vector<Broadcast> broadcasts);
  void do_status();
  void write_metrics();
  void do_watchdog();

  CommandLine command_line_;
  LosslessCheck check_;
  asio::io_context io_;
  asio::signal_set signals_;
  asio::steady_timer status_timer_;
  asio::steady_timer watchdog_timer_;
  std::vector<std::unique_ptr<Channel>> channels_;
  std::thread reload_thread_;
  std::atomic<bool> reloading_{false};
  // Set by SIGTERM/SIGINT on the io thread; the start-up worker and a reload that are
  // preparing a mesh read it too.
  std::atomic<bool> stopping_{false};
  int startup_signal_ = 0;          // SIGTERM or SIGINT while prepare_models ran
  bool prepared_ = false;           // prepare_models' worker is done (io thread only)
  bool reload_abandoned_ = false;  // written by the reload thread, read after joining it
  std::chrono::steady_clock::time_point reload_extended_;  // the reload's last EXTEND_TIMEOUT_USEC
  // For the rate over the last status interval.
  std::uint64_t last_wire_bytes_ = 0;
  std::chrono::steady_clock::time_point last_status_;
  int status_ticks_ = 0;
  std::string metrics_path_;  // --metrics; a reload may change it
  common::RepeatedFailure metrics_failure_{"metrics", "written again", std::chrono::minutes(1)};
};

}  // namespace meshcast::server
