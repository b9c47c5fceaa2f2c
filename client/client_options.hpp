// meshcast-client's options: the command line, or --config FILE with the same keys.
// Everything is validated here, so a bad value is one line and exit 2.
#pragma once

#include <chrono>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>

#include "client/rebuilder.hpp"
#include "client/region_of_interest.hpp"
#include "client/session.hpp"
#include "common/mesh_io.hpp"
#include "common/multicast.hpp"
#include "common/signing.hpp"

namespace meshcast::client {

// A bad option or value: one line on stderr, exit 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class ExitWhen { never, base, complete };

struct ClientOptions {
  common::GroupEndpoint group;
  std::string group_text;
  std::string interface;
  std::string source;  // --source: a source-specific join; empty: any sender
  std::string out;
  geometry::MeshFormat format = geometry::MeshFormat::ply;
  std::optional<std::chrono::microseconds> snapshot_every;
  std::size_t keep = 100;  // numbered snapshots per model; 0: all
  std::string status_path;
  std::string metrics_path;
  std::chrono::microseconds status_every{1'000'000};
  ExitWhen exit_when = ExitWhen::never;
  std::optional<std::chrono::microseconds> timeout;
  std::optional<RegionOfInterest> roi;
  std::size_t buffer_bytes = 64u << 20;
  EarlyPackets early = EarlyPackets::with_base;  // --early
  int rcvbuf = 8 << 20;
  std::size_t queue = 16384;
  std::size_t queue_bytes = 64u << 20;  // --queue-memory
  std::size_t max_vertices = Rebuilder::kDefaultMaxVertices;
  std::string log_level = "info";
  std::string verify_key_path;
  std::optional<common::PublicKey> verify_key;  // --verify-key: accept only datagrams it signed
  bool check = false;  // --check: validate everything, print what would be done, join nothing
};

// What the client joins, for its log lines: "239.255.0.1:5000 from 192.0.2.10 on eth0".
std::string join_text(const ClientOptions& o);

// nullopt with *exit_code = 0 after --help; throws UsageError for anything invalid.
std::optional<ClientOptions> parse_command_line(int argc, const char* const* argv, int* exit_code);

// "sphere:X,Y,Z,R" or "box:X0,Y0,Z0,X1,Y1,Z1"; throws UsageError.
RegionOfInterest parse_roi(const std::string& text);

}  // namespace meshcast::client
