#include "server/server_metrics.hpp"

#include "common/prometheus_text.hpp"

namespace meshcast::server {

std::string to_prometheus(const std::vector<ChannelMetrics>& channels, double updated_at) {
  common::PrometheusText out("meshcast_server_");
  out.build_info();
  out.family("info", "gauge", "The model and session each channel sends.");
  for (const auto& c : channels)
    out.sample("info", 1, {{"channel", c.channel}, {"model", c.model}, {"session", c.session}, {"group", c.group}});
  // One family per quantity, one sample per channel.
  auto per_channel = [&](const char* name, const char* type, const char* help, auto value_of) {
    out.family(name, type, help);
    for (const auto& c : channels) out.sample(name, static_cast<double>(value_of(c)), {{"channel", c.channel}});
  };
  per_channel("rate_bits_per_second", "gauge", "Configured rate, counting IP and UDP headers.",
              [](const ChannelMetrics& c) { return c.rate_bps; });
  per_channel("cycle_seconds", "gauge", "Time one carousel cycle takes at the rate.",
              [](const ChannelMetrics& c) { return c.cycle_seconds; });
  per_channel("datagrams_total", "counter", "Datagrams handed to the socket.",
              [](const ChannelMetrics& c) { return c.sent.datagrams; });
  per_channel("wire_bytes_total", "counter", "Bytes sent, counting IP and UDP headers.",
              [](const ChannelMetrics& c) { return c.wire_bytes; });
  per_channel("cycles_total", "counter", "Complete carousel cycles sent.",
              [](const ChannelMetrics& c) { return c.sent.cycles; });
  per_channel("dropped_total", "counter", "Datagrams dropped on purpose (--drop).",
              [](const ChannelMetrics& c) { return c.sent.dropped; });
  per_channel("send_errors_total", "counter", "Datagrams the network refused (skipped).",
              [](const ChannelMetrics& c) { return c.sent.send_errors; });
  per_channel("socket_reopens_total", "counter", "Sockets opened anew while sends failed (a re-created interface).",
              [](const ChannelMetrics& c) { return c.sent.reopens; });
  out.metric("updated_timestamp_seconds", "gauge", "When this file was written.", updated_at);
  return out.str();
}

}  // namespace meshcast::server
