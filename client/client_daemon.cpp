#include "client/client_daemon.hpp"

#include <sys/socket.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <CLI/CLI.hpp>
#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include "client/bounded_queue.hpp"
#include "client/early_option.hpp"
#include "client/event_slices.hpp"
#include "client/rebuilder.hpp"
#include "client/receiver.hpp"
#include "client/session.hpp"
#include "client/snapshot_writer.hpp"
#include "client/status_writer.hpp"
#include "common/cli_units.hpp"
#include "common/logging.hpp"
#include "common/sd_notify.hpp"
#include "common/tool_main.hpp"
#include "common/units.hpp"

namespace meshcast::client {
namespace {

using Clock = std::chrono::steady_clock;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::vector<double> parse_numbers(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      throw UsageError("--roi: not a number: " + item);
    }
    if (used != item.size() || !std::isfinite(value)) throw UsageError("--roi: not a number: " + item);
    out.push_back(value);
  }
  return out;
}

// The shared state of the two threads: flags the socket thread sets.
struct Signals {
  std::atomic<bool> stop{false};
  std::atomic<bool> snapshot{false};
};

// One unit of work for the rebuild thread: an event worth applying, with the announcement
// when the event needs it (a new base mesh or a new session).
struct Work {
  Event event;
  std::optional<proto::Announce> announce;
};
using WorkQueue = BoundedQueue<Work>;

// What the status needs from the socket thread's session, copied under a lock.
struct SessionView {
  SessionCounters counters;
  SessionState state = SessionState::listening;
  std::optional<std::uint64_t> id;
  std::string model;
  std::uint64_t vertices_received = 0;
  std::uint64_t vertices_total = 0;
  std::optional<Clock::time_point> first_packet;
  std::uint64_t queue_drops = 0;
};

// The socket thread's half: every datagram goes through the session at once, so copies
// and garbage cost nothing downstream; only new information is queued for the rebuild.
// When the queue is full the datagram is dropped before the session sees it, so it is
// not marked as seen and its next copy is taken.
class Intake {
 public:
  Intake(const SessionOptions& options, WorkQueue& queue) : session_(options), queue_(queue) {}

  void on_datagram(std::span<const std::uint8_t> datagram) {
    const auto now = Clock::now();
    if (queue_.full()) {
      std::lock_guard lock(mutex_);
      ++view_.queue_drops;
      if (!view_.first_packet) view_.first_packet = now;
      return;
    }
    auto event = session_.push(datagram);
    if (event.verdict == Verdict::invalid) {
      spdlog::debug("invalid datagram ({} bytes): {}", datagram.size(), proto::to_string(event.error));
    }
    if (event.verdict == Verdict::unsigned_datagram || event.verdict == Verdict::forged) {
      spdlog::debug("{} datagram ({} bytes) dropped", event.verdict == Verdict::forged ? "forged" : "unsigned",
                    datagram.size());
    }
    const bool useful = event.session_changed || event.base || !event.vertices.empty() || event.complete;
    if (useful) {
      Work work{std::move(event), std::nullopt};
      if (work.event.base || work.event.session_changed) work.announce = *session_.announce();
      queue_.try_push(std::move(work));  // room was checked; this thread is the only producer
    }
    std::lock_guard lock(mutex_);
    if (!view_.first_packet) view_.first_packet = now;
    view_.counters = session_.counters();
    view_.state = session_.state();
    view_.vertices_received = session_.vertices_received();
    if (view_.id != session_.session_id()) {
      view_.id = session_.session_id();
      const auto* a = session_.announce();
      view_.model = a ? a->model_name : std::string();
      view_.vertices_total = a ? a->stream_vertices : 0;
    }
  }

  SessionView view() const {
    std::lock_guard lock(mutex_);
    return view_;
  }

 private:
  Session session_;
  WorkQueue& queue_;
  mutable std::mutex mutex_;
  SessionView view_;
};

// The rebuild thread: the engine, snapshots and status.
class Worker {
 public:
  Worker(const ClientOptions& options, WorkQueue& queue, const Intake& intake, const Receiver& receiver,
         Signals& signals)
      : options_(options),
        queue_(queue),
        intake_(intake),
        receiver_(receiver),
        signals_(signals),
        rebuilder_(options.roi),
        snapshots_(options.out, options.format),
        status_(options.status_path, options.metrics_path) {}

  int run(Clock::time_point start, double started_at) {
    start_ = start;
    started_at_ = started_at;
    next_status_ = start_;
    next_snapshot_ = options_.snapshot_every ? start_ + *options_.snapshot_every : Clock::time_point::max();
    const auto watchdog = common::watchdog_interval();
    auto next_watchdog = start_;
    int exit_code = kExitOk;
    while (!signals_.stop.load()) {
      // Apply what is queued, checking the clock and flags between items.
      const auto until = Clock::now() + std::chrono::milliseconds(50);
      while (auto work = next_piece()) {
        apply(std::move(*work));
        if (done() || signals_.stop.load() || Clock::now() >= until) break;
      }
      const auto now = Clock::now();
      if (done()) break;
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
        spdlog::warn("timed out after {} s in state {}", std::chrono::duration<double>(now - start_).count(),
                     state());
        exit_code = kExitTimeout;
        break;
      }
    }
    common::notify_stopping();
    // On exit, whatever the reason: the last state of the model is on disk.
    if (changed_since_snapshot()) snapshot("exit");
    write_status();
    return exit_code;
  }

 private:
  // The next piece of work: an event with many vertex packets (the early ones released
  // with the base mesh, or an old session's on a session change) is cut into slices, so
  // that signals, status and the watchdog are served between slices however large the release.
  std::optional<Work> next_piece() {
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

  void apply(Work&& work) {
    const auto now = Clock::now();
    if (work.event.session_changed) {
      spdlog::info("session changed to {}", work.announce ? work.announce->model_name : std::string("?"));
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
                   announce_.base_vertices, announce_.base_faces, announce_.stream_vertices);
      snapshot("base", base);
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

  bool done() const {
    switch (options_.exit_when) {
      case ExitWhen::base: return base_at_.has_value();
      case ExitWhen::complete: return complete_at_.has_value();
      case ExitWhen::never: return false;
    }
    return false;
  }

  std::string state() const {
    if (rebuilder_.complete()) return "complete";
    if (rebuilder_.has_mesh()) return "building";
    return std::string(to_string(intake_.view().state == SessionState::listening ? SessionState::listening
                                                                                  : SessionState::base));
  }

  bool changed_since_snapshot() const {
    if (!rebuilder_.has_mesh()) return false;
    return !snapshot_of_ || snapshot_of_->first != session_serial_ ||
           snapshot_of_->second != rebuilder_.vertices_applied();
  }

  void snapshot(const char* why) {
    if (rebuilder_.has_mesh()) snapshot(why, rebuilder_.mesh());
  }
  void snapshot(const char* why, const geometry::Mesh& mesh) {
    std::string error;
    const auto path = snapshots_.write(mesh, rebuilder_.model_name(), &error);
    if (!path) {
      spdlog::error("snapshot ({}) failed: {}", why, error);
      return;
    }
    last_snapshot_ = *path;
    snapshot_of_ = {session_serial_, rebuilder_.vertices_applied()};
    spdlog::info("snapshot ({}): {} ({} vertices)", why, *path, mesh.n_vertices());
  }

  std::optional<double> since_start(const std::optional<Clock::time_point>& t) const {
    if (!t) return std::nullopt;
    return std::chrono::duration<double>(*t - start_).count();
  }
  std::optional<double> unix_time(const std::optional<Clock::time_point>& t) const {
    if (!t) return std::nullopt;
    return started_at_ + std::chrono::duration<double>(*t - start_).count();
  }

  StatusReport report() const {
    const SessionView view = intake_.view();
    StatusReport r;
    if (view.id) {
      char text[17];
      std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(*view.id));
      r.session = text;
    }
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
    r.kernel_drops = receiver_.kernel_drops();
    r.snapshots_written = snapshots_.written();
    r.last_snapshot = last_snapshot_;
    r.seconds_to_first_packet = since_start(view.first_packet);
    r.seconds_to_base = since_start(base_at_);
    r.seconds_to_complete = since_start(complete_at_);
    r.started_at = started_at_;
    r.updated_at = unix_now();
    r.first_packet_at = unix_time(view.first_packet);
    r.base_at = unix_time(base_at_);
    r.complete_at = unix_time(complete_at_);
    return r;
  }

  void write_status() {
    const auto r = report();
    warn_if_falling_behind(r);
    std::string error;
    if (status_.enabled() && !status_.write(r, &error)) spdlog::warn("status: {}", error);
    std::string line = r.state;
    if (!r.model.empty()) line += " " + r.model;
    if (r.vertices_total > 0)
      line += ": " + std::to_string(r.vertices_received) + "/" + std::to_string(r.vertices_total) + " vertices";
    line += ", " + std::to_string(r.packets_received) + " packets (" + std::to_string(r.packets_invalid) + " invalid)";
    common::notify_status(line);
  }

  // Drops are counters in the status file; falling behind is worth a line in the log too, at
  // most one every kDropWarningEvery, with what was dropped since the last.
  void warn_if_falling_behind(const StatusReport& r) {
    const std::uint64_t queue = r.queue_drops - warned_queue_drops_, kernel = r.kernel_drops - warned_kernel_drops_;
    const auto now = Clock::now();
    if (queue + kernel == 0 || (warned_at_ && now - *warned_at_ < kDropWarningEvery)) return;
    spdlog::warn("falling behind: {} datagrams dropped at the full queue (--queue) and {} by the kernel (--rcvbuf) "
                 "in the last {:.1f} s; later cycles bring them again",
                 queue, kernel, std::chrono::duration<double>(now - warned_at_.value_or(start_)).count());
    warned_queue_drops_ = r.queue_drops;
    warned_kernel_drops_ = r.kernel_drops;
    warned_at_ = now;
  }

  static constexpr std::size_t kSlice = 16;  // vertex packets per piece
  static constexpr auto kDropWarningEvery = std::chrono::seconds(10);

  const ClientOptions& options_;
  WorkQueue& queue_;
  std::deque<Work> pieces_;
  const Intake& intake_;
  const Receiver& receiver_;
  Signals& signals_;
  Rebuilder rebuilder_;
  SnapshotWriter snapshots_;
  StatusWriter status_;
  proto::Announce announce_;
  Clock::time_point start_;
  double started_at_ = 0;
  Clock::time_point next_status_, next_snapshot_;
  std::optional<Clock::time_point> base_at_, complete_at_;
  std::uint64_t warned_queue_drops_ = 0, warned_kernel_drops_ = 0;
  std::optional<Clock::time_point> warned_at_;
  std::uint64_t session_serial_ = 0;  // one per base mesh built
  std::optional<std::pair<std::uint64_t, std::uint64_t>> snapshot_of_;  // session serial, vertices applied
  std::string last_snapshot_;
};

// A receive buffer as large as asked: SO_RCVBUF is capped by net.core.rmem_max, which
// SO_RCVBUFFORCE may exceed when the process has CAP_NET_ADMIN.
void force_receive_buffer(asio::ip::udp::socket& socket, int bytes) {
  if (bytes <= 0) return;
  asio::socket_base::receive_buffer_size granted;
  std::error_code ec;
  socket.get_option(granted, ec);
  if (!ec && granted.value() >= bytes) return;  // Linux reports twice what was set
  if (::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) != 0) {
    spdlog::warn("receive buffer is {} bytes, not {} (raise net.core.rmem_max)", ec ? 0 : granted.value(), bytes);
  }
}

}  // namespace

RegionOfInterest parse_roi(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw UsageError("--roi must be sphere:X,Y,Z,R or box:X0,Y0,Z0,X1,Y1,Z1: " + text);
  const std::string shape = text.substr(0, colon);
  const auto v = parse_numbers(text.substr(colon + 1));
  if (shape == "sphere" && v.size() == 4 && v[3] > 0) return RegionOfInterest::sphere({v[0], v[1], v[2]}, v[3]);
  if (shape == "box" && v.size() == 6 && v[0] <= v[3] && v[1] <= v[4] && v[2] <= v[5])
    return RegionOfInterest::box({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
  throw UsageError("--roi must be sphere:X,Y,Z,R (R > 0) or box:X0,Y0,Z0,X1,Y1,Z1 (min <= max): " + text);
}

std::optional<ClientOptions> parse_command_line(int argc, const char* const* argv, int* exit_code) {
  CLI::App app{"meshcast-client: tunes in to a meshcast group at any moment, rebuilds the model as vertices "
               "arrive, and writes snapshots",
               "meshcast-client"};
  app.get_formatter()->column_width(36);
  std::string group, format = "ply", snapshot_every, status_every = "1s", exit_when, timeout, roi, buffer = "64M",
                     rcvbuf = "8M", early = "with-base";
  ClientOptions o;
  app.add_option("--group", group, "multicast group, 239.255.0.1:5000 or [ff15::1]:5000")
      ->required()
      ->type_name("ADDR:PORT");
  app.add_option("--interface", o.interface, "join on this interface (IPv4 address, name or index)")->type_name("IF");
  app.add_option("--out", o.out, "directory for snapshots")->required()->type_name("DIR");
  app.add_option("--format", format, "snapshot format: ply (binary, default), obj, off, stl")
      ->check(CLI::IsMember({"ply", "obj", "off", "stl"}))
      ->type_name("FORMAT");
  app.add_option("--snapshot-every", snapshot_every, "also write a snapshot this often (when the mesh changed)")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  app.add_option("--status", o.status_path, "status file (JSON, rewritten atomically)")->type_name("FILE");
  app.add_option("--metrics", o.metrics_path, "Prometheus textfile (for node_exporter)")->type_name("FILE");
  app.add_option("--status-every", status_every, "rewrite status and metrics this often (default 1s)")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  app.add_option("--exit-when", exit_when, "exit once the base mesh or the whole model is received")
      ->check(CLI::IsMember({"base", "complete"}))
      ->type_name("base|complete");
  app.add_option("--timeout", timeout, "give up after this long (exit 3)")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  app.add_option("--roi", roi, "refine only inside sphere:X,Y,Z,R or box:X0,Y0,Z0,X1,Y1,Z1")->type_name("REGION");
  app.add_option("--buffer", buffer, "memory for packets that arrive before the base mesh (default 64M)")
      ->check(common::size_validator())
      ->type_name("SIZE");
  add_early_option(app, early);
  app.add_option("--rcvbuf", rcvbuf, "socket receive buffer (default 8M)")
      ->check(common::size_validator())
      ->type_name("SIZE");
  app.add_option("--queue", o.queue, "datagrams queued between socket and rebuild thread (default 16384)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 24))
      ->type_name("N");
  app.add_option("--log-level", o.log_level, "trace|debug|info|warn|error|off (default info)")
      ->check(common::log_level_validator())
      ->type_name("LEVEL");
  app.add_flag("--check", o.check, "check the options, config file and paths, print what would be done, exit");
  app.add_option("--verify-key", o.verify_key_path,
                 "accept only datagrams signed with this Ed25519 public key (meshcast-keygen); count the rest")
      ->type_name("FILE");
  common::add_config_option(app);
  if (!common::parse_or_help<UsageError>(app, argc, argv)) {
    *exit_code = 0;
    return std::nullopt;
  }
  std::string error;
  auto endpoint = common::parse_group(group, &error);
  if (!endpoint) throw UsageError("--group: " + error);
  o.group = *endpoint;
  o.group_text = endpoint->to_string();
  o.format = *geometry::parse_mesh_format(format);
  if (!snapshot_every.empty()) {
    o.snapshot_every = common::parse_duration(snapshot_every);
    if (o.snapshot_every->count() <= 0) throw UsageError("--snapshot-every must be above 0");
  }
  o.status_every = *common::parse_duration(status_every);
  if (o.status_every.count() <= 0) throw UsageError("--status-every must be above 0");
  if (exit_when == "base") o.exit_when = ExitWhen::base;
  if (exit_when == "complete") o.exit_when = ExitWhen::complete;
  if (!timeout.empty()) o.timeout = common::parse_duration(timeout);
  if (!roi.empty()) o.roi = parse_roi(roi);
  o.buffer_bytes = *common::parse_size(buffer);
  o.early = parse_early(early);
  const auto rcv = *common::parse_size(rcvbuf);
  if (rcv > (1u << 30)) throw UsageError("--rcvbuf is at most 1G");
  o.rcvbuf = static_cast<int>(rcv);
  if (!o.verify_key_path.empty()) {
    try {
      o.verify_key = common::load_public_key(o.verify_key_path);
    } catch (const common::KeyFileError& e) {
      throw UsageError(std::string("--verify-key: ") + e.what());
    }
  }
  *exit_code = 0;
  return o;
}

int run_client(const ClientOptions& options) {
  asio::io_context io;
  // Signals first: a SIGTERM that arrives while joining must not kill the process unsaved.
  asio::signal_set signals(io, SIGTERM, SIGINT, SIGUSR1);
  Signals flags;
  std::function<void()> do_signal;
  do_signal = [&] {
    signals.async_wait([&](const std::error_code& error, int number) {
      if (error) return;
      if (number == SIGUSR1) {
        flags.snapshot = true;
      } else {
        spdlog::info("signal {}: writing the final snapshot and stopping", number);
        flags.stop = true;
      }
      do_signal();
    });
  };
  do_signal();

  common::ReceiverOptions receiver_options;
  receiver_options.interface = options.interface;
  receiver_options.rcvbuf = options.rcvbuf;
  // Tune-in is the join: the kernel queues datagrams from then on, so every seconds_to_*
  // counts from here, not from when the threads are ready to read them.
  const auto start = Clock::now();
  const double started_at = unix_now();
  auto socket = common::open_receiver(io, options.group, receiver_options);
  force_receive_buffer(socket, options.rcvbuf);
  WorkQueue queue(options.queue);
  SessionOptions session_options;
  session_options.buffer_bytes = options.buffer_bytes;
  session_options.early = options.early;
  if (options.verify_key) {
    session_options.verifier = std::make_shared<const common::Verifier>(*options.verify_key);
    spdlog::info("verifying signatures with Ed25519 key {} (fingerprint {}); unsigned and forged datagrams are dropped",
                 options.verify_key_path, common::fingerprint(*options.verify_key));
  }
  Intake intake(session_options, queue);
  Receiver receiver(std::move(socket), [&intake](std::span<const std::uint8_t> d) { intake.on_datagram(d); });
  receiver.start();
  spdlog::info("joined {}{}; receive buffer {} bytes", options.group_text,
               options.interface.empty() ? std::string() : " on " + options.interface, receiver.receive_buffer());
  common::notify_ready();

  Worker worker(options, queue, intake, receiver, flags);
  int exit_code = kExitOk;
  std::thread rebuild([&] {
    try {
      exit_code = worker.run(start, started_at);
    } catch (const std::exception& e) {
      spdlog::critical("rebuild thread: {}", e.what());
      exit_code = 1;
    }
    io.stop();
  });
  io.run();
  flags.stop = true;  // io stopped for another reason: let the worker finish too
  rebuild.join();
  receiver.stop();
  return exit_code;
}

}  // namespace meshcast::client
