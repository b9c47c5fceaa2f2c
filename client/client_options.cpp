#include "client/client_options.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>

#include "client/early_option.hpp"
#include "common/atomic_file.hpp"
#include "common/cli_units.hpp"
#include "common/tool_main.hpp"
#include "common/units.hpp"

namespace meshcast::client {
namespace {

constexpr std::uint64_t kFewestBufferBytes = 64 << 10;

// "1,2.5,-3": every item a finite number, none empty.
std::vector<double> parse_numbers(std::string_view text) {
  std::vector<double> out;
  for (;;) {
    const auto comma = text.find(',');
    const std::string_view item = text.substr(0, comma);
    double value = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size() || !std::isfinite(value))
      throw UsageError("--roi: not a number: \"" + std::string(item) + "\"");
    out.push_back(value);
    if (comma == std::string_view::npos) return out;
    text.remove_prefix(comma + 1);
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

std::string join_text(const ClientOptions& o) {
  std::string text = o.group_text;
  if (!o.source.empty()) text += " from " + o.source;
  if (!o.interface.empty()) text += " on " + o.interface;
  return text;
}

std::optional<ClientOptions> parse_command_line(int argc, const char* const* argv, int* exit_code) {
  CLI::App app{"meshcast-client: tunes in to a meshcast group at any moment, rebuilds the model as vertices "
               "arrive, and writes snapshots",
               "meshcast-client"};
  app.get_formatter()->column_width(36);
  std::string group, format = "ply", snapshot_every, status_every = "1s", exit_when, timeout, roi, buffer = "64M",
                     rcvbuf = "8M", early = "with-base", queue_memory = "64M";
  ClientOptions o;
  app.add_option("--group", group, "multicast group, 239.255.0.1:5000 or [ff15::1]:5000")
      ->required()
      ->type_name("ADDR:PORT");
  app.add_option("--interface", o.interface, "join on this interface (IPv4 address, name or index)")->type_name("IF");
  app.add_option("--source", o.source,
                 "hear only the sender with this address: a source-specific join (IGMPv3, MLDv2), so that the "
                 "kernel drops every other sender's datagrams")
      ->type_name("IP");
  app.add_option("--out", o.out, "directory for snapshots")->required()->type_name("DIR");
  app.add_option("--format", format, "snapshot format: ply (binary, default), obj, off, stl")
      ->check(common::unlabelled(CLI::IsMember({"ply", "obj", "off", "stl"})))
      ->type_name("FORMAT");
  app.add_option("--snapshot-every", snapshot_every, "also write a snapshot this often (when the mesh changed)")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  app.add_option("--keep", o.keep,
                 "numbered snapshots kept per model, an earlier run's included; older ones are deleted "
                 "(default 100, 0: all)")
      ->check(common::unlabelled(CLI::Range(std::size_t{0}, std::size_t{1} << 30)))
      ->type_name("N");
  app.add_option("--status", o.status_path, "status file (JSON, rewritten atomically)")->type_name("FILE");
  app.add_option("--metrics", o.metrics_path, "Prometheus textfile (for node_exporter)")->type_name("FILE");
  app.add_option("--status-every", status_every, "rewrite status and metrics this often (default 1s)")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  app.add_option("--exit-when", exit_when, "exit once the base mesh or the whole model is received")
      ->check(common::unlabelled(CLI::IsMember({"base", "complete"})))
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
      ->check(common::unlabelled(CLI::Range(std::size_t{1}, std::size_t{1} << 24)))
      ->type_name("N");
  app.add_option("--queue-memory", queue_memory,
                 "memory for what is queued between socket and rebuild thread (default 64M); the queue is full at "
                 "--queue datagrams or at this, whichever comes first")
      ->check(common::size_validator())
      ->type_name("SIZE");
  app.add_option("--max-vertices", o.max_vertices,
                 "the largest mesh rebuilt, in vertices, at about 280 bytes each (default 8388608: 2.3 GB); "
                 "a larger model is rebuilt from its first vertices, and the rest are counted (vertices_over_cap)")
      ->check(common::unlabelled(CLI::Range(Rebuilder::kFewestMaxVertices, Rebuilder::kMostMaxVertices)))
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
  // An empty value would quietly mean "none": no folder, or no verification at all.
  if (o.out.empty()) throw UsageError("--out: give a folder for the snapshots");
  if (app.count("--verify-key") > 0 && o.verify_key_path.empty())
    throw UsageError("--verify-key: give the server's public key file (an empty path would verify nothing)");
  std::string error;
  auto endpoint = common::parse_group(group, &error);
  if (!endpoint) throw UsageError("--group: " + error);
  o.group = *endpoint;
  o.group_text = endpoint->to_string();
  if (!o.source.empty() && !common::parse_source(o.source, o.group, &error)) throw UsageError("--source: " + error);
  o.format = *geometry::parse_mesh_format(format);
  if (!snapshot_every.empty()) {
    o.snapshot_every = common::parse_duration(snapshot_every);
    if (o.snapshot_every->count() <= 0) throw UsageError("--snapshot-every must be above 0");
  }
  o.status_every = *common::parse_duration(status_every);
  if (o.status_every.count() <= 0) throw UsageError("--status-every must be above 0");
  if (exit_when == "base") o.exit_when = ExitWhen::base;
  if (exit_when == "complete") o.exit_when = ExitWhen::complete;
  if (!timeout.empty()) {
    o.timeout = common::parse_duration(timeout);
    if (o.timeout->count() <= 0) throw UsageError("--timeout must be above 0");
  }
  if (!roi.empty()) o.roi = parse_roi(roi);
  o.buffer_bytes = *common::parse_size(buffer);
  // It holds the base mesh while it arrives (about 7 kB for 1000 faces), and the packets before it.
  if (o.buffer_bytes < kFewestBufferBytes) throw UsageError("--buffer is at least 64k");
  o.queue_bytes = *common::parse_size(queue_memory);
  if (o.queue_bytes < (1u << 20)) throw UsageError("--queue-memory is at least 1M");
  o.early = parse_early(early);
  const auto rcv = *common::parse_size(rcvbuf);
  if (rcv > (1u << 30)) throw UsageError("--rcvbuf is at most 1G");
  o.rcvbuf = static_cast<int>(rcv);
  if (!o.status_path.empty() && !o.metrics_path.empty() && common::same_file(o.status_path, o.metrics_path))
    throw UsageError("--status and --metrics name the same file: " + o.status_path);
  // Rewritten every --status-every: a path that cannot be written would fail each time.
  for (const auto& [option, path] : {std::pair{"--status", o.status_path}, std::pair{"--metrics", o.metrics_path}}) {
    if (path.empty()) continue;
    if (const auto why = common::unwritable_file(path); !why.empty()) throw UsageError(option + (": " + why));
  }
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

}  // namespace meshcast::client
