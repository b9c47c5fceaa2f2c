#include "client/rebuild_thread.hpp"

#include <algorithm>
#include <cstdio>

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "client/event_slices.hpp"
#include "common/sd_notify.hpp"
#include "proto/datagram.hpp"

namespace meshcast::client {
namespace {

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

RebuildThread::RebuildThread(const ClientOptions& options, WorkQueue& queue, const Intake& intake, Receiver& receiver,
                             Signals& signals)
    : options_(options),
      queue_(queue),
      intake_(intake),
      receiver_(receiver),
      signals_(signals),
      rebuilder_(options.roi, options.max_vertices),
      snapshots_(options.out, options.format, options.keep),
      status_(options.status_path, options.metrics_path),
      status_failure_(options.metrics_path.empty()  ? "status"
                      : options.status_path.empty() ? "metrics"
                                                    : "status and metrics",
                      "written again", std::chrono::minutes(1)) {}

Finish RebuildThread::run(Clock::time_point start) {
  start_ = start;
  silence_.emplace(start, kSilenceWarning);
  forgeries_.emplace(start, kForgeryWarningEvery);
  started_at_ = unix_now() - std::chrono::duration<double>(Clock::now() - start).count();
  next_status_ = start_;
  next_snapshot_ = options_.snapshot_every ? start_ + *options_.snapshot_every : Clock::time_point::max();
  const auto watchdog = common::watchdog_interval();
  auto next_watchdog = start_;
  Finish finish = Finish::stopped;
  while (!signals_.stop.load()) {
    // Apply what is queued, checking the clock and flags between items.
    const auto until = Clock::now() + std::chrono::milliseconds(50);
    while (auto work = next_piece()) {
      apply(std::move(*work));
      if (done() || signals_.stop.load() || Clock::now() >= until) break;
    }
    const auto now = Clock::now();
    if (done()) {
      finish = Finish::done;
      break;
    }
    if (signals_.snapshot.exchange(false)) snapshot("SIGUSR1");
    if (now >= next_snapshot_) {
      if (changed_since_snapshot()) snapshot("periodic");
      next_snapshot_ = now + *options_.snapshot_every;
    }
    if (now >= next_status_) {
      write_status();
      next_status_ = now + options_.status_every;
    }
    if (watchdog && now >= next_watchdog) {
      common::notify_watchdog();
      next_watchdog = now + *watchdog / 2;
    }
    if (options_.timeout && now - start_ >= *options_.timeout) {
      spdlog::warn("timed out after {:.1f} s in state {}", std::chrono::duration<double>(now - start_).count(),
                   state());
      finish = Finish::timed_out;
      break;
    }
  }
  common::notify_stopping();
  session_changes_.flush();
  // On exit, whatever the reason: the last state of the model is on disk, and one line says
  // where, or that there is no model yet.
  if (!rebuilder_.has_mesh() || changed_since_snapshot())
    snapshot("exit");  // with no model yet, it says so
  else
    spdlog::info("snapshot (exit): {} already holds the last state", last_snapshot_);
  write_status();
  if (changed_since_snapshot()) {
    spdlog::error("exiting without the model's last state on disk: its final snapshot could not be written ({})",
                  snapshot_error_);
    return Finish::unsaved;
  }
  if (latest_behind_) {
    spdlog::error("exiting with the model's last state in {}, but not under {} ({})", last_snapshot_,
                  snapshots_.latest_path(rebuilder_.model_name()), snapshot_error_);
    return Finish::unsaved;
  }
  return finish;
}

// The next piece of work: an event with many vertex packets (the early ones released with
// the base mesh, or an old session's on a session change) is cut into slices, so that
// signals, status and the watchdog are served between slices however large the release.
std::optional<Work> RebuildThread::next_piece() {
  if (pieces_.empty()) {
    auto work = queue_.pop_for(std::chrono::milliseconds(20));
    if (!work) return std::nullopt;
    for (auto& slice : slice_event(std::move(work->event), kSlice)) {
      Work piece{std::move(slice), std::nullopt};
      if (piece.event.session_changed || piece.event.base) piece.announce = std::move(work->announce);
      pieces_.push_back(std::move(piece));
    }
  }
  Work piece = std::move(pieces_.front());
  pieces_.pop_front();
  return piece;
}

void RebuildThread::apply(Work&& work) {
  const auto now = Clock::now();
  if (work.event.session_changed) {
    session_changes_.changed(work.announce ? work.announce->model_name : std::string("?"), now);
    // The old model's final snapshot, before the rebuild starts over.
    if (rebuilder_.has_mesh() && changed_since_snapshot()) snapshot("session changed");
    base_at_.reset();
    complete_at_.reset();
  }
  if (work.announce) announce_ = *work.announce;
  // The base snapshot is the bare base mesh, before the engine is set up and the early
  // vertices go in.
  const auto on_base = [&](const geometry::Mesh& base) {
    base_at_ = now;
    ++session_serial_;
    spdlog::info("base mesh of {} complete: {} vertices, {} faces; {} vertices to come", announce_.model_name,
                 base.n_vertices(), base.n_faces(), announce_.stream_vertices);
    // Faces OpenMesh refused (a non-manifold or hostile blob): the mesh lacks them.
    if (base.n_faces() < announce_.base_faces)
      spdlog::warn("base mesh of {}: {} of its {} faces refused (not manifold)", announce_.model_name,
                   announce_.base_faces - base.n_faces(), announce_.base_faces);
    snapshot("base", base);
    if (const std::uint64_t total = std::uint64_t{announce_.base_vertices} + announce_.stream_vertices;
        total > rebuilder_.max_vertices())
      spdlog::warn("{} has {} vertices: only the first {} are rebuilt (--max-vertices; the base mesh goes in whole)",
                   announce_.model_name, total,
                   std::max<std::uint64_t>(rebuilder_.max_vertices(), announce_.base_vertices));
    common::notify_status("building " + announce_.model_name);
  };
  const auto applied = rebuilder_.apply(std::move(work.event), work.announce ? &*work.announce : nullptr, on_base);
  if (applied.complete) {
    complete_at_ = Clock::now();
    spdlog::info("model {} complete: {} vertices inserted", rebuilder_.model_name(),
                 rebuilder_.engine()->stats().inserted);
    if (changed_since_snapshot()) snapshot("complete");
    write_status();
  }
}

bool RebuildThread::done() const {
  switch (options_.exit_when) {
    case ExitWhen::base: return base_at_.has_value();
    case ExitWhen::complete: return complete_at_.has_value();
    case ExitWhen::never: return false;
  }
  return false;
}

std::string RebuildThread::state() const {
  if (rebuilder_.complete()) return "complete";
  if (rebuilder_.has_mesh()) return "building";
  return std::string(
      to_string(intake_.view().state == SessionState::listening ? SessionState::listening : SessionState::base));
}

bool RebuildThread::changed_since_snapshot() const {
  if (!rebuilder_.has_mesh()) return false;
  return !snapshot_of_ || snapshot_of_->first != session_serial_ ||
         snapshot_of_->second != rebuilder_.vertices_applied();
}

// The model as it is now; with none yet (SIGUSR1 or an exit while listening), one line says so.
void RebuildThread::snapshot(const char* why) {
  if (rebuilder_.has_mesh()) return snapshot(why, rebuilder_.mesh());
  spdlog::info("snapshot ({}): none to write, no base mesh yet (state {}){}", why, state(),
               last_snapshot_.empty() ? "" : "; " + last_snapshot_ + " holds an earlier session's model");
}

void RebuildThread::snapshot(const char* why, const geometry::Mesh& mesh) {
  snapshot_error_.clear();
  const auto written = snapshots_.write(mesh, rebuilder_.model_name(), &snapshot_error_);
  if (!written) {
    ++snapshots_failed_;
    snapshot_failure_.failed(fmt::format("({}) failed: {}", why, snapshot_error_));
    return;
  }
  // The numbered file holds this state: it is not written again until the model changes.
  last_snapshot_ = written->path;
  snapshot_of_ = {session_serial_, rebuilder_.vertices_applied()};
  spdlog::info("snapshot ({}): {} ({} vertices)", why, written->path, mesh.n_vertices());
  latest_behind_ = !written->latest_error.empty();
  if (!latest_behind_) return snapshot_failure_.succeeded();
  ++snapshots_failed_;
  snapshot_error_ = written->latest_error;
  snapshot_failure_.failed(fmt::format("({}) {} still holds an older file: {}", why,
                                       snapshots_.latest_path(rebuilder_.model_name()), snapshot_error_));
}

std::optional<double> RebuildThread::since_start(const std::optional<Clock::time_point>& t) const {
  if (!t) return std::nullopt;
  return std::chrono::duration<double>(*t - start_).count();
}

std::optional<double> RebuildThread::unix_time(const std::optional<Clock::time_point>& t) const {
  if (!t) return std::nullopt;
  return started_at_ + std::chrono::duration<double>(*t - start_).count();
}

StatusReport RebuildThread::report(const SessionView& view) const {
  StatusReport r;
  if (view.id) r.session = proto::session_hex(*view.id);
  r.model = view.model;
  r.state = state();
  r.group = options_.group_text;
  const auto& k = view.counters;
  r.sessions = k.sessions;
  r.vertices_received = view.vertices_received;
  r.vertices_total = view.vertices_total;
  if (const auto* engine = rebuilder_.engine()) {
    r.vertices_inserted = engine->stats().inserted;
    r.mesh_vertices = engine->mesh().n_vertices();
    r.vertices_over_cap = rebuilder_.over_cap();
    r.mesh_faces = engine->mesh().n_faces();
    r.memory_bytes = engine->memory_bytes();
  }
  r.packets_received = k.packets_received + view.queue_drops;
  r.packets_accepted = k.packets_accepted;
  r.packets_duplicate = k.packets_duplicate;
  r.packets_invalid = k.packets_invalid;
  r.packets_other_session = k.packets_other_session;
  r.packets_lost_estimate = k.packets_lost_estimate;
  r.packets_buffer_dropped = k.packets_buffer_dropped;
  r.packets_unsigned = k.packets_unsigned;
  r.packets_forged = k.packets_forged;
  r.queue_drops = view.queue_drops;
  r.session_bytes = view.session_bytes;
  r.kernel_drops = receiver_.kernel_drops();
  r.rejoins = receiver_.reopens();
  r.snapshots_written = snapshots_.written();
  r.snapshots_failed = snapshots_failed_;
  r.last_snapshot = last_snapshot_;
  r.seconds_to_first_packet = since_start(view.first_packet);
  r.seconds_to_base = since_start(base_at_);
  r.seconds_to_complete = since_start(complete_at_);
  r.started_at = started_at_;
  r.updated_at = unix_now();
  r.first_packet_at = unix_time(view.first_packet);
  r.last_packet_at = unix_time(view.last_packet);
  r.base_at = unix_time(base_at_);
  r.complete_at = unix_time(complete_at_);
  return r;
}

void RebuildThread::write_status() {
  const SessionView view = intake_.view();
  const auto r = report(view);
  warn_if_falling_behind(r);
  warn_if_silent(view);
  rejoin_if_silent(view);
  warn_if_refused(view);
  warn_if_forged(view);
  session_changes_.tick();  // a storm that stopped: its last minute's count
  if (status_.enabled()) {
    std::string error;
    if (status_.write(r, &error))
      status_failure_.succeeded();
    else
      status_failure_.failed(error);
  }
  std::string line = r.state;
  if (!r.model.empty()) line += " " + r.model;
  if (r.vertices_total > 0)
    line += ": " + std::to_string(r.vertices_received) + "/" + std::to_string(r.vertices_total) + " vertices";
  line += ", " + std::to_string(r.packets_received) + " packets (" + std::to_string(r.packets_invalid) + " invalid)";
  common::notify_status(line);
}

// Drops are counters in the status file; falling behind is worth a line in the log too, at
// most one every kDropWarningEvery, with what was dropped since the last.
void RebuildThread::warn_if_falling_behind(const StatusReport& r) {
  const std::uint64_t queue = r.queue_drops - warned_queue_drops_, kernel = r.kernel_drops - warned_kernel_drops_;
  const auto now = Clock::now();
  if (queue + kernel == 0 || (warned_at_ && now - *warned_at_ < kDropWarningEvery)) return;
  spdlog::warn(
      "falling behind: {} datagrams dropped at the full queue (--queue, --queue-memory) and {} by the "
      "kernel (--rcvbuf) in the last {:.1f} s; later cycles bring them again",
      queue, kernel, std::chrono::duration<double>(now - warned_at_.value_or(start_)).count());
  warned_queue_drops_ = r.queue_drops;
  warned_kernel_drops_ = r.kernel_drops;
  warned_at_ = now;
}

void RebuildThread::warn_if_silent(const SessionView& view) {
  const auto now = Clock::now();
  switch (silence_->update(view.last_packet, now)) {
    case SilenceWatch::Change::none: break;
    case SilenceWatch::Change::never_heard:
      spdlog::warn(
          "no datagram in {} s since joining {}: check the group, the interface, {}that the server "
          "sends, and the firewall",
          std::chrono::duration_cast<std::chrono::seconds>(now - start_).count(), join_text(options_),
          options_.source.empty() ? "" : "the source, ");
      break;
    case SilenceWatch::Change::went_quiet:
      spdlog::warn("no datagram for {} s: the broadcast stopped, or the network is down; the model so far stays "
                   "(state {})",
                   std::chrono::duration_cast<std::chrono::seconds>(now - *view.last_packet).count(), state());
      break;
    case SilenceWatch::Change::heard_again:
      spdlog::info("datagrams again, after {:.1f} s without one",
                   std::chrono::duration<double>(silence_->last_silence()).count());
      break;
  }
}

void RebuildThread::warn_if_refused(const SessionView& view) {
  if (const auto line = refusals_.update(view.state, view.counters, Clock::now())) spdlog::warn("{}", *line);
}

void RebuildThread::warn_if_forged(const SessionView& view) {
  if (const auto line = forgeries_->update(view.counters.packets_forged, Clock::now())) spdlog::warn("{}", *line);
}

// An interface deleted and made again (a VPN's tun, a USB adapter) takes the socket's
// membership with it, and nothing joins it back: while the broadcast is quiet, the group is
// joined anew on a fresh socket, first after rejoin_wait() and then less often, up to every
// kSilenceWarning. Where nothing was wrong it costs a membership report.
void RebuildThread::rejoin_if_silent(const SessionView& view) {
  const unsigned nth = silence_->rejoin_due(view.last_packet, Clock::now(), rejoin_wait());
  if (nth == 0) return;
  if (nth == 1)
    spdlog::info(
        "no datagram for {:.0f} s: joining {} anew on a fresh socket, and again while nothing comes, at most every "
        "{} s (an interface that was made again has lost the membership)",
        std::chrono::duration<double>(Clock::now() - view.last_packet.value_or(start_)).count(), join_text(options_),
        std::chrono::duration_cast<std::chrono::seconds>(kSilenceWarning).count());
  receiver_.reopen();
}

// kFirstRejoin, or 8 of the announced broadcast's datagram gaps where that is longer (a slow
// broadcast is not a broken one), never more than kSilenceWarning.
RebuildThread::Clock::duration RebuildThread::rejoin_wait() const {
  const auto limit = std::chrono::duration_cast<std::chrono::microseconds>(kSilenceWarning);
  std::chrono::microseconds gaps = std::chrono::duration_cast<std::chrono::microseconds>(kFirstRejoin);
  if (announce_.packets_per_cycle > 0) {
    // Clamped before it is scaled: a forged ANNOUNCE may claim any cycle time.
    const std::uint64_t gap_us = std::min<std::uint64_t>(announce_.cycle_us / announce_.packets_per_cycle,
                                                         static_cast<std::uint64_t>(limit.count()));
    gaps = std::max(gaps, 8 * std::chrono::microseconds(gap_us));
  }
  return std::min(gaps, limit);
}

}  // namespace meshcast::client
