// Multicast socket set-up for the thin Asio shells: parse "ADDR:PORT" groups and open
// sender and receiver sockets on a chosen interface, IPv4 and IPv6 alike.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <asio/io_context.hpp>
#include <asio/ip/address.hpp>
#include <asio/ip/udp.hpp>

namespace meshcast::common {

struct GroupEndpoint {
  asio::ip::address address;
  unsigned short port = 0;
  std::string to_string() const;  // "239.255.0.1:5000", "[ff15::1]:5000"
};

// "239.255.0.1:5000" or "[ff15::1]:5000". A group that is not multicast, or a
// missing or zero port, is nullopt with a one-line reason in *error (if given).
std::optional<GroupEndpoint> parse_group(std::string_view text, std::string* error);

// A sender's address for a source-specific join to `group`: unicast and of the group's
// family. nullopt with a one-line reason in *error (if given).
std::optional<asio::ip::address> parse_source(std::string_view text, const GroupEndpoint& group, std::string* error);

struct SenderOptions {
  std::string interface;  // IPv4 address, interface name or index; empty: the routing table decides
  int ttl = 1;            // multicast hops
  bool loopback = true;   // deliver to receivers on this host too
  std::string source;     // bind to this source address (and, for IPv4, send from its interface)
  int sndbuf = 0;         // SO_SNDBUF bytes; 0 keeps the system default
};

struct ReceiverOptions {
  std::string interface;  // as for SenderOptions
  int rcvbuf = 0;         // SO_RCVBUF bytes; 0 keeps the system default
  // A unicast address of the group's family: join (source, group) only (IGMPv3, MLDv2), so
  // that the kernel drops every other sender's datagrams. Empty: any source.
  std::string source;
};

// A socket connected to the group, ready for send(). Throws std::system_error
// whose what() is one line naming the step that failed.
asio::ip::udp::socket open_sender(asio::io_context& io, const GroupEndpoint& group, const SenderOptions& options);

// A socket bound to the group's port (shared with other receivers on the host via
// SO_REUSEADDR) that has joined the group on the interface (from options.source alone, if
// given). Throws std::system_error.
asio::ip::udp::socket open_receiver(asio::io_context& io, const GroupEndpoint& group, const ReceiverOptions& options);

}  // namespace meshcast::common
