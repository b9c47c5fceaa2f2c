// The client's progress as a JSON status file and a Prometheus textfile, both
// rewritten atomically so that a reader (a script, node_exporter) never sees half of one.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace meshcast::client {

// One picture of the client; the shell fills it, the writers format it.
struct StatusReport {
  std::string session;   // 16 hex digits; empty while listening
  std::string model;
  std::string state;     // listening | base | building | complete
  std::string group;
  std::uint64_t sessions = 0;
  std::uint64_t vertices_inserted = 0;   // by the engine into the mesh
  std::uint64_t vertices_received = 0;   // distinct stream vertices received
  std::uint64_t vertices_total = 0;      // stream vertices the announcement promises
  std::uint64_t vertices_over_cap = 0;    // dropped: the mesh had --max-vertices
  std::uint64_t mesh_vertices = 0;
  std::uint64_t mesh_faces = 0;
  std::uint64_t packets_received = 0;
  std::uint64_t packets_accepted = 0;
  std::uint64_t packets_duplicate = 0;
  std::uint64_t packets_invalid = 0;
  std::uint64_t packets_other_session = 0;
  std::uint64_t packets_lost_estimate = 0;
  std::uint64_t packets_buffer_dropped = 0;  // early packets beyond --buffer
  std::uint64_t packets_unsigned = 0;        // --verify-key: dropped, no signature
  std::uint64_t packets_forged = 0;          // --verify-key: dropped, the signature fails
  std::uint64_t queue_drops = 0;             // socket thread -> rebuild thread
  std::uint64_t kernel_drops = 0;            // SO_RXQ_OVFL: the socket buffer overflowed
  std::uint64_t rejoins = 0;                 // fresh sockets joined while the broadcast was quiet
  std::uint64_t snapshots_written = 0;
  std::uint64_t snapshots_failed = 0;        // attempts that failed, or left the latest name behind
  std::string last_snapshot;
  std::uint64_t memory_bytes = 0;            // engine estimate
  std::uint64_t session_bytes = 0;           // what the session holds (Session::memory_bytes)
  // Since the client started; nullopt until it happens.
  std::optional<double> seconds_to_first_packet, seconds_to_base, seconds_to_complete;
  // Unix times in seconds.
  double started_at = 0, updated_at = 0;
  std::optional<double> first_packet_at, last_packet_at, base_at, complete_at;
};

nlohmann::json to_json(const StatusReport& report);
// Prometheus text exposition format, metric names prefixed meshcast_client_.
std::string to_prometheus(const StatusReport& report);

// Either path may be empty (not written).
class StatusWriter {
 public:
  StatusWriter(std::string status_path, std::string metrics_path);

  // Writes both files; false with *error naming the first failure.
  bool write(const StatusReport& report, std::string* error);
  bool enabled() const { return !status_path_.empty() || !metrics_path_.empty(); }

 private:
  std::string status_path_;
  std::string metrics_path_;
};

}  // namespace meshcast::client
