// meshcast-server's --metrics text: each family once, one sample per channel.
#include "server/server_metrics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "common/version.hpp"

namespace meshcast::server {
namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(ServerMetrics, OneFamilyPerQuantityAndOneSamplePerChannel) {
  ChannelMetrics east{"east", "fan\"disk", "00000000deadbeef", "239.255.1.1:5000", 7'000'000, 1234, 0.5, {}};
  east.sent.datagrams = 10;
  east.sent.cycles = 3;
  east.sent.send_errors = 1;
  east.sent.reopens = 2;
  ChannelMetrics west{"west", "bunny", "0000000000000001", "[ff15::2]:5001", 1'000'000, 99, 2.0, {}};
  west.sent.dropped = 4;
  const auto text = to_prometheus({east, west}, 1700000000.5);
  EXPECT_EQ(count(text, "# TYPE meshcast_server_datagrams_total counter\n"), 1u);
  EXPECT_NE(text.find("meshcast_server_info{channel=\"east\",model=\"fan\\\"disk\",session=\"00000000deadbeef\","
                      "group=\"239.255.1.1:5000\"} 1\n"),
            std::string::npos)
      << text;
  for (const char* line :
       {"meshcast_server_datagrams_total{channel=\"east\"} 10\n", "meshcast_server_cycles_total{channel=\"east\"} 3\n",
        "meshcast_server_send_errors_total{channel=\"east\"} 1\n",
        "meshcast_server_socket_reopens_total{channel=\"east\"} 2\n",
        "meshcast_server_dropped_total{channel=\"west\"} 4\n",
        "meshcast_server_wire_bytes_total{channel=\"west\"} 99\n",
        "meshcast_server_rate_bits_per_second{channel=\"east\"} 7000000\n",
        "meshcast_server_cycle_seconds{channel=\"west\"} 2\n",
        "meshcast_server_updated_timestamp_seconds 1700000000.5\n"})
    EXPECT_NE(text.find(line), std::string::npos) << line << text;
  const std::string build =
      "meshcast_server_build_info{version=\"" + std::string(common::release()) + "\",protocol=\"1\"} 1\n";
  EXPECT_EQ(count(text, build), 1u) << text;
  // A family's samples follow its TYPE line, before the next family.
  const auto type = text.find("# TYPE meshcast_server_cycles_total");
  EXPECT_LT(type, text.find("meshcast_server_cycles_total{channel=\"east\"}"));
  EXPECT_LT(text.find("meshcast_server_cycles_total{channel=\"west\"}"), text.find("# HELP meshcast_server_dropped"));
}

}  // namespace
}  // namespace meshcast::server
