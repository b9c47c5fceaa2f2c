// The rebuild thread of meshcast-client: applies the queued work to the rebuilder, and
// writes the snapshots and the status, serving signals, timers and the watchdog between
// pieces of work.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "client/client_options.hpp"
#include "client/forgery_watch.hpp"
#include "client/intake.hpp"
#include "client/rebuilder.hpp"
#include "client/receiver.hpp"
#include "client/refusal_watch.hpp"
#include "client/session_change_log.hpp"
#include "client/silence_watch.hpp"
#include "client/snapshot_writer.hpp"
#include "client/status_writer.hpp"
#include "common/repeated_failure.hpp"

namespace meshcast::client {

// What the socket thread tells the rebuild thread: flags it sets from signal handlers.
struct Signals {
  std::atomic<bool> stop{false};
  std::atomic<bool> snapshot{false};
};

// Why RebuildThread::run returned: told to stop, --exit-when reached, --timeout, or
// (whatever the reason) with the model's last state not on disk, its final snapshot failed,
// or not under the latest name.
enum class Finish { stopped, done, timed_out, unsaved };

class RebuildThread {
 public:
  using Clock = std::chrono::steady_clock;

  RebuildThread(const ClientOptions& options, WorkQueue& queue, const Intake& intake, Receiver& receiver,
                Signals& signals);

  // Runs until stopped, done or timed out, then writes the final snapshot and status.
  // `start` is the join, from which every seconds_to_* counts.
  Finish run(Clock::time_point start);

 private:
  std::optional<Work> next_piece();
  void apply(Work&& work);
  bool done() const;
  std::string state() const;
  bool changed_since_snapshot() const;
  void snapshot(const char* why);
  void snapshot(const char* why, const geometry::Mesh& mesh);
  std::optional<double> since_start(const std::optional<Clock::time_point>& t) const;
  std::optional<double> unix_time(const std::optional<Clock::time_point>& t) const;
  StatusReport report(const SessionView& view) const;
  void write_status();
  void warn_if_falling_behind(const StatusReport& r);
  void warn_if_silent(const SessionView& view);
  void rejoin_if_silent(const SessionView& view);
  void warn_if_refused(const SessionView& view);
  void warn_if_forged(const SessionView& view);
  Clock::duration rejoin_wait() const;

  static constexpr std::size_t kSlice = 16;  // vertex packets per piece
  static constexpr auto kDropWarningEvery = std::chrono::seconds(10);
  // A broadcast paces its datagrams evenly, so this long without one is not a slow server.
  static constexpr auto kSilenceWarning = std::chrono::seconds(30);
  static constexpr auto kFirstRejoin = std::chrono::seconds(5);
  // Datagrams refused this long with no session adopted: a tune-in waits at most a segment.
  static constexpr auto kRefusalWarning = std::chrono::seconds(10);
  // Forgeries in any state: a count at most this often (a flood is thousands a second).
  static constexpr auto kForgeryWarningEvery = std::chrono::minutes(1);

  const ClientOptions& options_;
  WorkQueue& queue_;
  std::deque<Work> pieces_;
  const Intake& intake_;
  Receiver& receiver_;
  Signals& signals_;
  Rebuilder rebuilder_;
  SnapshotWriter snapshots_;
  StatusWriter status_;
  proto::Announce announce_;
  Clock::time_point start_;
  double started_at_ = 0;  // start_ in Unix time
  Clock::time_point next_status_, next_snapshot_;
  std::optional<Clock::time_point> base_at_, complete_at_;
  std::uint64_t warned_queue_drops_ = 0, warned_kernel_drops_ = 0;
  std::optional<Clock::time_point> warned_at_;
  std::optional<SilenceWatch> silence_;  // from run()
  RefusalWatch refusals_{kRefusalWarning, std::chrono::minutes(5)};
  std::optional<ForgeryWatch> forgeries_;  // from run()
  SessionChangeLog session_changes_;
  std::uint64_t session_serial_ = 0;  // one per base mesh built
  std::optional<std::pair<std::uint64_t, std::uint64_t>> snapshot_of_;  // session serial, vertices applied
  std::string last_snapshot_;
  // Why the last snapshot attempt failed, or left the latest name behind it; "" if it worked.
  std::string snapshot_error_;
  bool latest_behind_ = false;       // the last numbered file is not under the latest name
  std::uint64_t snapshots_failed_ = 0;
  // A failing snapshot (a full disk, a folder in the way of the latest name): logged when it
  // starts, then once a minute, not at every --snapshot-every.
  common::RepeatedFailure snapshot_failure_{"snapshot", "written again", std::chrono::minutes(1)};
  // A failing status or metrics write (a full disk, say): logged when it starts, then once a
  // minute, under the name of the files it writes.
  common::RepeatedFailure status_failure_;
};

}  // namespace meshcast::client
