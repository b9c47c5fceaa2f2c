// meshcast-server's --metrics file: what each channel has sent, in Prometheus' text format
// (for node_exporter's textfile collector), one sample per channel, labelled by channel.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "server/sender_stats.hpp"

namespace meshcast::server {

struct ChannelMetrics {
  std::string channel, model, session, group;  // session: 16 hex digits
  std::uint64_t rate_bps = 0;                  // configured, counting IP and UDP headers
  std::uint64_t wire_bytes = 0;                // sent, counting IP and UDP headers
  double cycle_seconds = 0;
  SenderStats sent;
};

// `updated_at`: Unix time in seconds.
std::string to_prometheus(const std::vector<ChannelMetrics>& channels, double updated_at);

}  // namespace meshcast::server
