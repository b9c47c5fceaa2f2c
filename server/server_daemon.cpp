#include "server/server_daemon.hpp"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <sys/prctl.h>

#include <asio/executor_work_guard.hpp>
#include <asio/post.hpp>
#include <spdlog/spdlog.h>

#include "common/atomic_file.hpp"
#include "common/logging.hpp"
#include "common/sd_notify.hpp"
#include "common/units.hpp"
#include "common/version.hpp"
#include "server/decompose/decomposer.hpp"
#include "proto/datagram.hpp"
#include "server/server_metrics.hpp"

namespace meshcast::server {
namespace {

constexpr auto kStatusInterval = std::chrono::seconds(1);
constexpr int kLogEveryTicks = 60;  // an info line a minute; the rest at debug
// While models are prepared (minutes for 1M vertices with the check on the decomposition), the
// service manager's timeout is pushed back by kPrepareGrace every kPrepareTick: at start-up
// its start timeout (90 s by default), so a long preparation is not killed and restarted;
// in a reload the same timeout, which systemd arms on RELOADING=1 and on expiry marks the
// reload failed.
constexpr auto kPrepareTick = std::chrono::seconds(10);
constexpr auto kPrepareGrace = std::chrono::seconds(30);

std::uint64_t wire_bytes(const Channel& channel) {
  const auto& s = channel.stats();
  const auto overhead = channel.config().group.address.is_v6() ? kIpv6UdpOverhead : kIpv4UdpOverhead;
  return s.bytes + s.datagrams * overhead;
}

void log_ignored(int signal) {
  spdlog::info("signal {} ({}): ignored, the server has no use for it", signal, strsignal(signal));
}

}  // namespace

ServerDaemon::ServerDaemon(CommandLine command_line, const ServerConfig& config, LosslessCheck check)
    : command_line_(std::move(command_line)),
      check_(std::move(check)),
      signals_(io_, SIGINT, SIGTERM, SIGHUP),
      status_timer_(io_),
      watchdog_timer_(io_),
      metrics_path_(config.metrics_path) {
  // SIGUSR1 asks a meshcast-client for a snapshot: `pkill -USR1 meshcast` must not kill the
  // server, nor must a stray SIGUSR2, nor a write to a closed pipe (stderr's reader gone).
  signals_.add(SIGUSR1);
  signals_.add(SIGUSR2);
  std::signal(SIGPIPE, SIG_IGN);
  // Everything that can fail comes before the first log line, so bad input is one line.
  auto broadcasts = prepare_models(config);
  if (stopping_) return;  // run() says so and returns
  std::vector<std::vector<std::string>> descriptions;
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    descriptions.push_back(describe(config.channels[i], broadcasts[i]));
    channels_.push_back(open_channel(config.channels[i], std::move(broadcasts[i])));
  }
  for (const auto& lines : descriptions) {
    for (const auto& line : lines) spdlog::info("{}", line);
  }
}

ServerDaemon::~ServerDaemon() {
  if (reload_thread_.joinable()) reload_thread_.join();
}

// A 1M-vertex mesh takes minutes to prepare (decimation and its check): a worker does it
// while this thread waits for SIGTERM or SIGINT, which stops the preparation. A signal that
// comes once the worker is done waits in the signal set for run().
std::vector<Broadcast> ServerDaemon::prepare_models(const ServerConfig& config) {
  std::vector<Broadcast> broadcasts;
  std::exception_ptr failure;
  auto busy = asio::make_work_guard(io_);
  std::thread worker([&] {
    try {
      for (const auto& channel_config : config.channels)
        broadcasts.push_back(prepare_broadcast(channel_config, &stopping_, check_));
    } catch (const DecomposeStopped&) {
      // stopping_ is set: nothing to rethrow
    } catch (...) {
      failure = std::current_exception();
    }
    asio::post(io_, [this, &busy] {
      busy.reset();
      signals_.cancel();
      status_timer_.cancel();
      prepared_ = true;
    });
  });
  wait_while_preparing();
  extend_start_timeout();
  io_.run();
  io_.restart();
  worker.join();
  if (failure) std::rethrow_exception(failure);
  return broadcasts;
}

void ServerDaemon::wait_while_preparing() {
  signals_.async_wait([this](const std::error_code& ec, int signal) {
    if (ec) return;
    if (signal == SIGTERM || signal == SIGINT) {
      startup_signal_ = signal;
      stopping_ = true;
      return;
    }
    if (signal == SIGHUP)
      spdlog::warn("SIGHUP while preparing the models at start-up: ignored");
    else
      log_ignored(signal);
    // Not once prepared_: a wait that had completed when it was cancelled still runs
    // here, and waiting again would keep the start-up's io_.run() from returning.
    if (!prepared_) wait_while_preparing();
  });
}

void ServerDaemon::extend_start_timeout() {
  common::notify_extend_timeout(kPrepareGrace);
  common::notify_status("preparing the models");
  status_timer_.expires_after(kPrepareTick);
  status_timer_.async_wait([this](const std::error_code& ec) {
    // prepared_ too: a wait already completed when it was cancelled still runs, unerrored.
    if (!ec && !prepared_) extend_start_timeout();
  });
}

int ServerDaemon::run() {
  if (startup_signal_ != 0) {
    common::notify_stopping();
    spdlog::info("signal {} while preparing the models: stopped before sending",
                 startup_signal_ == SIGTERM ? "TERM" : "INT");
    return 0;
  }
  // Timers wake within a microsecond rather than Linux's default 50 µs slack: pacing at
  // 200 Mbit/s sends a datagram every 50 µs.
  prctl(PR_SET_TIMERSLACK, 1000UL, 0, 0, 0);
  for (auto& channel : channels_) channel->start();
  last_status_ = std::chrono::steady_clock::now();
  common::notify_ready();
  spdlog::info("{}: sending on {} channel{}", common::version_line("meshcast-server"), channels_.size(),
               channels_.size() == 1 ? "" : "s");
  do_signal();
  do_status();
  do_watchdog();
  io_.run();
  if (reload_thread_.joinable()) reload_thread_.join();
  if (reload_abandoned_) spdlog::info("a reload was still preparing its models: abandoned");
  write_metrics();  // the final counts
  std::uint64_t datagrams = 0;
  for (const auto& channel : channels_) datagrams += channel->stats().datagrams;
  spdlog::info("stopped after {} datagrams", datagrams);
  spdlog::default_logger()->flush();
  return 0;
}

void ServerDaemon::do_signal() {
  signals_.async_wait([this](const std::error_code& ec, int signal) {
    if (ec) return;
    switch (signal) {
      case SIGHUP: start_reload(); break;
      case SIGUSR1:
      case SIGUSR2: log_ignored(signal); break;
      default: stop(signal == SIGTERM ? "signal TERM" : "signal INT"); return;
    }
    do_signal();
  });
}

std::unique_ptr<Channel> ServerDaemon::open_channel(const ChannelConfig& config, Broadcast broadcast) {
  return std::make_unique<Channel>(io_, config, std::move(broadcast), [this] { on_channel_finished(); });
}

// A channel with --cycles has sent them; the daemon stops once every channel has.
void ServerDaemon::on_channel_finished() {
  for (const auto& channel : channels_) {
    if (!channel->finished()) return;
  }
  std::uint64_t cycles = 0;
  for (const auto& channel : channels_) cycles += channel->stats().cycles;
  stop("sent " + std::to_string(cycles) + " cycle" + (cycles == 1 ? "" : "s"));
}

void ServerDaemon::stop(const std::string& why) {
  if (stopping_.exchange(true)) return;
  spdlog::info("{}: stopping", why);
  common::notify_stopping();
  for (auto& channel : channels_) channel->stop();
  status_timer_.cancel();
  watchdog_timer_.cancel();
  signals_.cancel();
}

void ServerDaemon::start_reload() {
  if (reloading_.exchange(true)) {
    spdlog::warn("SIGHUP: a reload is already running");
    return;
  }
  common::notify_reloading();
  common::notify_extend_timeout(kPrepareGrace);
  reload_extended_ = std::chrono::steady_clock::now();
  spdlog::info("SIGHUP: reloading the config and the models");
  if (reload_thread_.joinable()) reload_thread_.join();
  // Models are loaded (and meshes prepared) off the io thread, so sending goes on meanwhile.
  reload_thread_ = std::thread([this] {
    try {
      auto config = resolve_config(command_line_);
      std::vector<Broadcast> broadcasts;
      for (const auto& channel_config : config.channels)
        broadcasts.push_back(prepare_broadcast(channel_config, &stopping_, check_));
      asio::post(io_, [this, config = std::move(config), broadcasts = std::move(broadcasts)]() mutable {
        apply(std::move(config), std::move(broadcasts));
      });
    } catch (const DecomposeStopped&) {
      reload_abandoned_ = true;  // the daemon is stopping: nothing to apply
    } catch (const std::exception& e) {
      std::string what = e.what();
      asio::post(io_, [this, what] {
        spdlog::error("reload failed, still sending the old channels: {}", what);
        reloading_ = false;
        common::notify_ready();
      });
    }
  });
}

void ServerDaemon::apply(ServerConfig config, std::vector<Broadcast> broadcasts) {
  reloading_ = false;
  if (stopping_) return;
  try {
    common::setup_logging(config.log_level, "meshcast-server");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
  metrics_path_ = config.metrics_path;
  // Match first, open second, swap last: if a socket fails to open, nothing has changed.
  std::vector<int> reuse(config.channels.size(), -1);
  std::vector<bool> taken(channels_.size(), false);
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    for (std::size_t c = 0; c < channels_.size(); ++c) {
      if (!taken[c] && channels_[c]->same_as(config.channels[i], broadcasts[i])) {
        taken[c] = true;
        reuse[i] = static_cast<int>(c);
        break;
      }
    }
  }
  std::vector<std::unique_ptr<Channel>> next(config.channels.size());
  try {
    for (std::size_t i = 0; i < config.channels.size(); ++i) {
      if (reuse[i] >= 0) continue;
      for (const auto& line : describe(config.channels[i], broadcasts[i])) spdlog::info("{}", line);
      next[i] = open_channel(config.channels[i], std::move(broadcasts[i]));
    }
  } catch (const std::exception& e) {
    spdlog::error("reload failed, still sending the old channels: {}", e.what());
    common::notify_ready();
    return;
  }
  for (std::size_t i = 0; i < config.channels.size(); ++i) {
    if (reuse[i] < 0) continue;
    next[i] = std::move(channels_[static_cast<std::size_t>(reuse[i])]);
    spdlog::info("[{}] unchanged, session {:016x} goes on", config.channels[i].name, next[i]->carousel().session_id());
  }
  for (auto& channel : channels_) {
    if (channel) channel->stop();
  }
  channels_ = std::move(next);
  for (auto& channel : channels_) channel->start();  // a no-op for the channels that go on
  last_wire_bytes_ = 0;
  for (const auto& channel : channels_) last_wire_bytes_ += wire_bytes(*channel);
  common::notify_ready();
  spdlog::info("reloaded: sending on {} channel{}", channels_.size(), channels_.size() == 1 ? "" : "s");
}

void ServerDaemon::do_status() {
  status_timer_.expires_after(kStatusInterval);
  status_timer_.async_wait([this](const std::error_code& ec) {
    // stopping_ too: a wait that completed before SIGTERM cancelled it still runs, with no
    // error, and re-arming then would keep io_.run() from ever returning.
    if (ec || stopping_) return;
    const auto now = std::chrono::steady_clock::now();
    if (reloading_ && now - reload_extended_ >= kPrepareTick) {
      common::notify_extend_timeout(kPrepareGrace);
      reload_extended_ = now;
    }
    const double seconds = std::chrono::duration<double>(now - last_status_).count();
    std::uint64_t wire = 0;
    std::uint64_t cycles = 0;
    std::uint64_t dropped = 0;
    std::uint64_t errors = 0;
    for (const auto& channel : channels_) {
      wire += wire_bytes(*channel);
      cycles += channel->stats().cycles;
      dropped += channel->stats().dropped;
      errors += channel->stats().send_errors;
    }
    const double rate = seconds > 0 && wire >= last_wire_bytes_ ? (wire - last_wire_bytes_) * 8.0 / seconds : 0.0;
    last_wire_bytes_ = wire;
    last_status_ = now;
    char status[256];
    std::snprintf(status, sizeof status, "%zu channel%s, %llu cycles, %s, %llu dropped, %llu send errors",
                  channels_.size(), channels_.size() == 1 ? "" : "s", static_cast<unsigned long long>(cycles),
                  common::format_rate(rate).c_str(), static_cast<unsigned long long>(dropped),
                  static_cast<unsigned long long>(errors));
    common::notify_status(status);
    write_metrics();
    if (++status_ticks_ % kLogEveryTicks == 0) {
      spdlog::info("{}", status);
    } else {
      spdlog::debug("{}", status);
    }
    do_status();
  });
}

void ServerDaemon::do_watchdog() {
  const auto interval = common::watchdog_interval();
  if (!interval) return;
  common::notify_watchdog();
  watchdog_timer_.expires_after(*interval / 2);
  watchdog_timer_.async_wait([this](const std::error_code& ec) {
    if (!ec && !stopping_) do_watchdog();
  });
}

void ServerDaemon::write_metrics() {
  if (metrics_path_.empty()) return;
  std::vector<ChannelMetrics> metrics;
  for (const auto& channel : channels_) {
    metrics.push_back({channel->config().name, channel->carousel().announce().model_name,
                       proto::session_hex(channel->carousel().session_id()),
                       channel->config().group.to_string(), channel->config().rate_bps, wire_bytes(*channel),
                       std::chrono::duration<double>(channel->carousel().cycle_time()).count(), channel->stats()});
  }
  const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::string error;
  if (common::write_file_atomically(metrics_path_, to_prometheus(metrics, now), &error, common::Durability::renamed))
    metrics_failure_.succeeded();
  else
    metrics_failure_.failed(error);
}

}  // namespace meshcast::server
