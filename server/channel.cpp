#include "server/channel.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include "common/mesh_io.hpp"
#include "common/read_file.hpp"
#include "common/multicast.hpp"
#include "common/signing.hpp"
#include "common/stream_file_io.hpp"
#include "common/units.hpp"
#include "proto/datagram.hpp"
#include "server/decompose/decomposer.hpp"

namespace meshcast::server {
namespace {

std::size_t header_overhead(const ChannelConfig& config) {
  return config.group.address.is_v6() ? kIpv6UdpOverhead : kIpv4UdpOverhead;
}

proto::Stream load_stream(const ChannelConfig& config, std::string* origin, const std::atomic<bool>* stop,
                          const LosslessCheck& check) {
  const auto& path = config.model;
  if (const auto why = common::unreadable_file(path); !why.empty())
    throw ConfigError("cannot read model " + path + ": " + why);
  if (common::is_stream_file(path)) {
    auto load = common::read_stream_file(path);
    if (!load.ok()) throw ConfigError("cannot read model " + path + ": " + load.error);
    *origin = "stream file";
    if (!config.mesh_options_given.empty())
      spdlog::warn("[{}] {}: no effect, since {} is a stream file (they are meshcast-prep's options for making one)",
                   config.name, fmt::join(config.mesh_options_given, ", "), path);
    return std::move(load.stream);
  }
  const auto started = std::chrono::steady_clock::now();
  auto load = geometry::read_mesh(path);
  if (!load.ok()) throw ConfigError("cannot read model " + load.error);  // which starts with the path
  DecomposeOptions options;
  options.base_faces = config.base_faces;
  options.quant_bits = config.quant_bits;
  if (config.feature_angle_deg) options.feature_angle_deg = *config.feature_angle_deg;
  options.model_name = std::filesystem::path(path).stem().string().substr(0, proto::kMaxModelName);
  options.stop = stop;
  Decomposition decomposition;
  try {
    decomposition = check ? decompose_checked(load.mesh, options, check, config.check) : decompose(load.mesh, options);
  } catch (const DecomposeStopped&) {
    throw;
  } catch (const std::exception& e) {
    throw ConfigError("cannot prepare model " + path + ": " + e.what());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  char text[128];
  const auto& s = decomposition.summary;
  if (s.lossless_hausdorff)
    std::snprintf(text, sizeof text, "mesh prepared in %.2f s, %d decomposition%s checked: lossless Hausdorff %.3f%%",
                  seconds, s.decompositions, s.decompositions == 1 ? "" : "s", 100 * *s.lossless_hausdorff);
  else
    std::snprintf(text, sizeof text, "mesh prepared in %.2f s", seconds);
  *origin = text;
  return std::move(decomposition.stream);
}

std::string seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, s < 10 ? "%.3f s" : "%.1f s", s);
  return text;
}

}  // namespace

Broadcast prepare_broadcast(const ChannelConfig& config, const std::atomic<bool>* stop, const LosslessCheck& check) {
  Broadcast broadcast;
  const auto stream = load_stream(config, &broadcast.origin, stop, check);
  if (stream.base.positions.size() < 3 || stream.base.faces.empty()) {
    throw ConfigError("model " + config.model + " has no base mesh");
  }
  // A signed datagram stays within --packet-size: its payloads leave room for the trailer.
  const std::size_t signature = config.sign_key ? proto::kSignatureSize : 0;
  const auto packets = proto::packetize(stream, config.packet_size - signature);
  // For the latency rule the trailer is one more fixed cost per datagram, like the headers.
  const auto overhead = header_overhead(config) + signature;
  const auto k = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(packets.chunks.size()));
  std::uint32_t j = 1;
  if (config.j > 0) {
    j = config.j;
    if (j > k) {
      spdlog::warn("[{}] j = {} is more than the {} chunks; using j = {}", config.name, j, k, k);
      j = k;
    }
  } else if (config.latency) {
    j = j_for_latency(packets, *config.latency, config.rate_bps, overhead);
    const auto segment = segment_time(packets, j, config.rate_bps, overhead);
    if (segment > *config.latency) {
      spdlog::warn("[{}] latency {} ms is out of reach at {}: even j = {} gives segments of {} ms", config.name,
                   config.latency->count() / 1000.0, common::format_rate(static_cast<double>(config.rate_bps)), j,
                   segment.count() / 1000.0);
    }
  }
  Seal seal;
  if (config.sign_key) {
    // Signed once here: the send loop repeats these bytes and never signs.
    seal = [key = &*config.sign_key](std::span<std::uint8_t> datagram) { key->seal(datagram); };
  }
  broadcast.carousel = std::make_shared<const Carousel>(packets, j, config.rate_bps, header_overhead(config), seal);
  broadcast.n = static_cast<std::uint32_t>(stream.base.positions.size() + stream.vertices.size());
  return broadcast;
}

// fmt, not a fixed buffer: a long model or key path must not cut the line short.
std::vector<std::string> describe(const ChannelConfig& config, const Broadcast& broadcast) {
  const auto& c = *broadcast.carousel;
  const auto& a = c.announce();
  const double s = static_cast<double>(a.cycle_us) / 1e6;
  const double extra = static_cast<double>((a.j - 1) * c.base_bytes());
  const double without = static_cast<double>(c.bytes_per_cycle()) - extra;
  const std::string& name = config.name;
  std::vector<std::string> lines;
  // The first line is --check's too: whether the datagrams are signed belongs in it.
  lines.push_back(fmt::format("[{}] {} ({}, {}) -> {} at {}, session {}, {}", name, a.model_name, config.model,
                              broadcast.origin, config.group.to_string(),
                              common::format_rate(static_cast<double>(config.rate_bps)),
                              proto::session_hex(c.session_id()), config.sign_key ? "signed" : "unsigned"));
  lines.push_back(fmt::format(
      "[{}] n = {} vertices ({} base + {} stream), m = {}, k = {}, j = {}; {} packets per cycle "
      "({} base fragments, {} vertex packets), {} bytes per cycle",
      name, broadcast.n, a.base_vertices, a.stream_vertices, a.chunk_size, a.chunks, a.j, a.packets_per_cycle,
      a.base_fragments, a.vertex_packets, c.bytes_per_cycle()));
  if (config.sign_key)
    lines.push_back(fmt::format("[{}] signed: Ed25519 key {} (fingerprint {}), {} bytes per datagram", name,
                                config.sign_key_path, common::fingerprint(config.sign_key->public_key()),
                                proto::kSignatureSize));
  lines.push_back(fmt::format(
      "[{}] cycle time s = {}, segment time s/j = {}, expected tune-in wait s/(2j) = {}; "
      "redundancy (j-1)/k = {:.2f}%, measured extra bytes per cycle {:.0f} = {:.2f}%",
      name, seconds(s), seconds(s / a.j), seconds(s / (2.0 * a.j)), a.chunks ? 100.0 * (a.j - 1) / a.chunks : 0.0,
      extra, without > 0 ? 100.0 * extra / without : 0.0));
  if (config.cycles != 0)
    lines.push_back(fmt::format("[{}] stops after {} cycle{}", name, config.cycles, config.cycles == 1 ? "" : "s"));
  return lines;
}

std::string check_line(const ChannelConfig& config, const Broadcast& broadcast) {
  const auto& a = broadcast.carousel->announce();
  return fmt::format("{}, j = {}, cycle {}", describe(config, broadcast).front(), a.j,
                     seconds(static_cast<double>(a.cycle_us) / 1e6));
}

Channel::Channel(asio::io_context& io, ChannelConfig config, Broadcast broadcast, std::function<void()> on_finished)
    : config_(std::move(config)), broadcast_(std::move(broadcast)) {
  auto socket = common::open_sender(io, config_.group, config_.sender);
  SenderSettings settings;
  settings.name = config_.name;
  settings.rate_bps = config_.rate_bps;
  settings.header_overhead = header_overhead(config_);
  settings.drop = config_.drop;
  settings.seed = config_.seed;
  settings.cycles = config_.cycles;
  auto reopen = [&io, group = config_.group, options = config_.sender] {
    return common::open_sender(io, group, options);
  };
  sender_ =
      Sender::create(io, std::move(socket), broadcast_.carousel, settings, std::move(on_finished), std::move(reopen));
}

Channel::~Channel() { sender_->stop(); }

bool Channel::same_as(const ChannelConfig& config, const Broadcast& broadcast) const {
  const auto& a = config_;
  const auto& b = config;
  // The name too: it labels the channel's log lines and metrics, which must follow the config.
  return a.name == b.name && a.group.address == b.group.address && a.group.port == b.group.port &&
         a.sender.interface == b.sender.interface && a.sender.ttl == b.sender.ttl &&
         a.sender.loopback == b.sender.loopback && a.sender.source == b.sender.source && a.rate_bps == b.rate_bps &&
         a.drop == b.drop && a.seed == b.seed && a.cycles == b.cycles &&
         broadcast_.carousel->session_id() == broadcast.carousel->session_id() &&
         broadcast_.carousel->cycle() == broadcast.carousel->cycle();
}

}  // namespace meshcast::server
