#include "client/status_writer.hpp"

#include <cstdio>
#include <ctime>

#include <spdlog/spdlog.h>

#include "common/atomic_file.hpp"
#include "common/prometheus_text.hpp"
#include "common/version.hpp"

namespace meshcast::client {
namespace {

nlohmann::json optional_number(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

// RFC 3339 in UTC with milliseconds, for people reading the file.
std::string iso_time(double unix_seconds) {
  const auto whole = static_cast<std::time_t>(unix_seconds);
  std::tm tm{};
  gmtime_r(&whole, &tm);
  char text[64];
  const int ms = static_cast<int>((unix_seconds - static_cast<double>(whole)) * 1000.0);
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms < 0 ? 0 : (ms > 999 ? 999 : ms));
  return text;
}

nlohmann::json optional_time(const std::optional<double>& value) {
  return value ? nlohmann::json(iso_time(*value)) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json to_json(const StatusReport& r) {
  nlohmann::json j;
  j["version"] = common::release();
  j["session"] = r.session;
  j["model"] = r.model;
  j["state"] = r.state;
  j["group"] = r.group;
  j["sessions"] = r.sessions;
  j["vertices_inserted"] = r.vertices_inserted;
  j["vertices_received"] = r.vertices_received;
  j["vertices_total"] = r.vertices_total;
  j["vertices_over_cap"] = r.vertices_over_cap;
  j["mesh_vertices"] = r.mesh_vertices;
  j["mesh_faces"] = r.mesh_faces;
  j["packets_received"] = r.packets_received;
  j["packets_accepted"] = r.packets_accepted;
  j["packets_duplicate"] = r.packets_duplicate;
  j["packets_invalid"] = r.packets_invalid;
  j["packets_other_session"] = r.packets_other_session;
  j["packets_lost_estimate"] = r.packets_lost_estimate;
  j["packets_buffer_dropped"] = r.packets_buffer_dropped;
  j["packets_unsigned"] = r.packets_unsigned;
  j["packets_forged"] = r.packets_forged;
  j["queue_drops"] = r.queue_drops;
  j["kernel_drops"] = r.kernel_drops;
  j["rejoins"] = r.rejoins;
  j["snapshots_written"] = r.snapshots_written;
  j["snapshots_failed"] = r.snapshots_failed;
  j["last_snapshot"] = r.last_snapshot;
  j["memory_bytes"] = r.memory_bytes;
  j["session_bytes"] = r.session_bytes;
  j["seconds_to_first_packet"] = optional_number(r.seconds_to_first_packet);
  j["seconds_to_base"] = optional_number(r.seconds_to_base);
  j["seconds_to_complete"] = optional_number(r.seconds_to_complete);
  j["started_at"] = iso_time(r.started_at);
  j["updated_at"] = iso_time(r.updated_at);
  j["first_packet_at"] = optional_time(r.first_packet_at);
  j["last_packet_at"] = optional_time(r.last_packet_at);
  j["base_at"] = optional_time(r.base_at);
  j["complete_at"] = optional_time(r.complete_at);
  return j;
}

std::string to_prometheus(const StatusReport& r) {
  common::PrometheusText out("meshcast_client_");
  out.build_info();
  out.family("info", "gauge", "The session and model being received.");
  out.sample("info", 1, {{"session", r.session}, {"model", r.model}, {"state", r.state}, {"group", r.group}});
  out.family("state", "gauge", "1 for the state the session is in.");
  for (const char* s : {"listening", "base", "building", "complete"}) out.sample("state", r.state == s, {{"state", s}});
  auto counter = [&](const char* name, const char* help, std::uint64_t n) {
    out.metric(name, "counter", help, static_cast<double>(n));
  };
  auto gauge = [&](const char* name, const char* help, double value) { out.metric(name, "gauge", help, value); };
  counter("sessions_total", "Sessions adopted.", r.sessions);
  gauge("vertices_inserted", "Stream vertices inserted into the mesh.", static_cast<double>(r.vertices_inserted));
  gauge("vertices_received", "Distinct stream vertices received.", static_cast<double>(r.vertices_received));
  gauge("vertices_total", "Stream vertices the announcement promises.", static_cast<double>(r.vertices_total));
  gauge("vertices_over_cap", "Stream vertices dropped: the mesh had --max-vertices.",
        static_cast<double>(r.vertices_over_cap));
  gauge("mesh_vertices", "Vertices of the rebuilt mesh.", static_cast<double>(r.mesh_vertices));
  gauge("mesh_faces", "Faces of the rebuilt mesh.", static_cast<double>(r.mesh_faces));
  counter("packets_received_total", "Datagrams received.", r.packets_received);
  counter("packets_accepted_total", "Datagrams that carried new information, and the session's announcements.",
          r.packets_accepted);
  counter("packets_duplicate_total", "Datagrams already seen.", r.packets_duplicate);
  counter("packets_invalid_total", "Datagrams dropped as invalid.", r.packets_invalid);
  counter("packets_other_session_total", "Valid datagrams of another session.", r.packets_other_session);
  counter("packets_lost_estimate_total", "Datagrams missing from the cycle sequence.", r.packets_lost_estimate);
  counter("packets_buffer_dropped_total", "Early datagrams beyond the buffer cap.", r.packets_buffer_dropped);
  counter("packets_unsigned_total", "Unsigned datagrams dropped by a verifying client.", r.packets_unsigned);
  counter("packets_forged_total", "Datagrams whose signature failed verification.", r.packets_forged);
  counter("queue_drops_total", "Datagrams dropped between socket and rebuild thread.", r.queue_drops);
  counter("kernel_drops_total", "Datagrams the kernel dropped (socket buffer full).", r.kernel_drops);
  counter("rejoins_total", "Fresh sockets that joined the group while the broadcast was quiet.", r.rejoins);
  counter("snapshots_written_total", "Snapshot files written.", r.snapshots_written);
  counter("snapshots_failed_total", "Snapshot attempts that failed, or left the latest name on an older file.",
          r.snapshots_failed);
  gauge("memory_bytes", "Rebuild engine memory estimate.", static_cast<double>(r.memory_bytes));
  gauge("session_bytes",
        "Bytes the session holds: early datagrams (up to --buffer), the base mesh being collected, and what it has.",
        static_cast<double>(r.session_bytes));
  if (const auto s = r.seconds_to_first_packet) gauge("seconds_to_first_packet", "Start to first datagram.", *s);
  if (r.seconds_to_base) gauge("seconds_to_base", "Start to base mesh complete.", *r.seconds_to_base);
  if (r.seconds_to_complete) gauge("seconds_to_complete", "Start to model complete.", *r.seconds_to_complete);
  // An alert on time() minus this finds a broadcast gone quiet (the log says so after 30 s).
  if (r.last_packet_at) gauge("last_packet_timestamp_seconds", "When the last datagram came.", *r.last_packet_at);
  gauge("updated_timestamp_seconds", "When this file was written.", r.updated_at);
  return out.str();
}

StatusWriter::StatusWriter(std::string status_path, std::string metrics_path)
    : status_path_(std::move(status_path)), metrics_path_(std::move(metrics_path)) {
  for (const auto* path : {&status_path_, &metrics_path_})
    if (!path->empty())
      if (const auto n = common::remove_stale_temporaries(*path))
        spdlog::info("removed {} stale temporary file(s) beside {} (left by a writer that was killed)", n, *path);
}

bool StatusWriter::write(const StatusReport& report, std::string* error) {
  bool ok = true;
  if (!status_path_.empty()) ok = common::write_file_atomically(status_path_, to_json(report).dump(2) + "\n", error);
  if (!metrics_path_.empty())
    ok = common::write_file_atomically(metrics_path_, to_prometheus(report), ok ? error : nullptr) && ok;
  return ok;
}

}  // namespace meshcast::client
