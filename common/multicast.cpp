#include "common/multicast.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <iterator>
#include <system_error>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <asio/ip/multicast.hpp>

namespace meshcast::common {
namespace {

using asio::ip::udp;

[[noreturn]] void fail(std::error_code ec, const std::string& what) { throw std::system_error(ec, what); }

// Where to send and join: an interface index and, for IPv4, an address on it.
struct Interface {
  unsigned index = 0;
  asio::ip::address_v4 v4 = asio::ip::address_v4::any();
};

// The index of the interface that holds `address`, or 0 if none does.
unsigned index_of_address(const asio::ip::address& address) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return 0;
  unsigned index = 0;
  for (ifaddrs* it = list; it != nullptr && index == 0; it = it->ifa_next) {
    if (it->ifa_addr == nullptr) continue;
    if (address.is_v4() && it->ifa_addr->sa_family == AF_INET) {
      const auto* in = reinterpret_cast<const sockaddr_in*>(it->ifa_addr);
      if (asio::ip::address_v4(ntohl(in->sin_addr.s_addr)) == address.to_v4()) index = if_nametoindex(it->ifa_name);
    } else if (address.is_v6() && it->ifa_addr->sa_family == AF_INET6) {
      const auto* in6 = reinterpret_cast<const sockaddr_in6*>(it->ifa_addr);
      asio::ip::address_v6::bytes_type bytes;
      std::copy(std::begin(in6->sin6_addr.s6_addr), std::end(in6->sin6_addr.s6_addr), bytes.begin());
      if (asio::ip::address_v6(bytes) == asio::ip::address_v6(address.to_v6().to_bytes())) {
        index = if_nametoindex(it->ifa_name);
      }
    }
  }
  freeifaddrs(list);
  return index;
}

// "127.0.0.1", "lo", "1", "fe80::1": what the user named as the interface.
Interface resolve_interface(const std::string& text, bool v6_group) {
  Interface result;
  if (text.empty()) return result;
  std::error_code ec;
  auto address = asio::ip::make_address(text, ec);
  if (!ec) {
    if (address.is_v4()) result.v4 = address.to_v4();
    // IPv4 joins by address alone; IPv6 needs the index of the interface that holds it.
    if (v6_group || address.is_v6()) {
      result.index = index_of_address(address);
      if (result.index == 0) fail(std::make_error_code(std::errc::no_such_device), "no interface has address " + text);
    }
    return result;
  }
  unsigned number = 0;
  auto [end, parse_ec] = std::from_chars(text.data(), text.data() + text.size(), number);
  if (parse_ec == std::errc{} && end == text.data() + text.size()) {
    result.index = number;
    return result;
  }
  result.index = if_nametoindex(text.c_str());
  if (result.index == 0) fail(std::make_error_code(std::errc::no_such_device), "no such interface: " + text);
  return result;
}

// IPv4 through ip_mreqn: it takes an address, an index or both.
void set_ipv4_membership(udp::socket& socket, int option, const asio::ip::address_v4* group, const Interface& itf,
                         std::error_code& ec) {
  ip_mreqn request{};
  if (group != nullptr) request.imr_multiaddr.s_addr = htonl(group->to_uint());
  request.imr_address.s_addr = htonl(itf.v4.to_uint());
  request.imr_ifindex = static_cast<int>(itf.index);
  if (setsockopt(socket.native_handle(), IPPROTO_IP, option, &request, sizeof request) != 0) {
    ec = std::error_code(errno, std::system_category());
  }
}

// A source-specific join (RFC 3678's protocol-independent form, for IPv4 and IPv6 alike).
// It names the interface by index: an IPv4 interface given by address is looked up.
void join_source_group(udp::socket& socket, const asio::ip::address& group, const asio::ip::address& source,
                       Interface itf, std::error_code& ec) {
  if (itf.index == 0 && !itf.v4.is_unspecified()) {
    itf.index = index_of_address(itf.v4);
    if (itf.index == 0) {
      ec = std::make_error_code(std::errc::no_such_device);
      return;
    }
  }
  group_source_req request{};
  request.gsr_interface = itf.index;
  const udp::endpoint group_end(group, 0), source_end(source, 0);
  std::memcpy(&request.gsr_group, group_end.data(), group_end.size());
  std::memcpy(&request.gsr_source, source_end.data(), source_end.size());
  const int level = group.is_v6() ? IPPROTO_IPV6 : IPPROTO_IP;
  if (setsockopt(socket.native_handle(), level, MCAST_JOIN_SOURCE_GROUP, &request, sizeof request) != 0) {
    ec = std::error_code(errno, std::system_category());
  }
}

// A sender's or receiver's --source, checked: nullopt if empty; throws std::system_error
// with parse_source's reason.
std::optional<asio::ip::address> source_of(const std::string& text, const GroupEndpoint& group) {
  if (text.empty()) return std::nullopt;
  std::string why;
  auto source = parse_source(text, group, &why);
  if (!source) fail(std::make_error_code(std::errc::invalid_argument), why);
  return source;
}

}  // namespace

std::optional<asio::ip::address> parse_source(std::string_view text, const GroupEndpoint& group, std::string* error) {
  auto reject = [&](const std::string& why) -> std::optional<asio::ip::address> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  std::error_code ec;
  const auto address = asio::ip::make_address(std::string(text), ec);
  if (ec) return reject("not a source address: " + std::string(text));
  if (address.is_multicast() || address.is_unspecified())
    return reject("a source is a sender's unicast address: " + std::string(text));
  if (address.is_v6() != group.address.is_v6())
    return reject("source " + std::string(text) + " is not of the group's family (" + group.to_string() + ")");
  return address;
}

std::string GroupEndpoint::to_string() const {
  // Appended piecewise: "[" + std::string trips a GCC 12 -Wrestrict false positive.
  std::string text;
  if (address.is_v6()) text += '[';
  text += address.to_string();
  if (address.is_v6()) text += ']';
  text += ':';
  text += std::to_string(port);
  return text;
}

std::optional<GroupEndpoint> parse_group(std::string_view text, std::string* error) {
  auto reject = [&](const std::string& why) -> std::optional<GroupEndpoint> {
    if (error != nullptr) *error = why;
    return std::nullopt;
  };
  std::string_view host;
  std::string_view port_text;
  if (!text.empty() && text.front() == '[') {
    auto close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      return reject("group must be [IPV6]:PORT: " + std::string(text));
    }
    host = text.substr(1, close - 1);
    port_text = text.substr(close + 2);
  } else {
    auto colon = text.rfind(':');
    if (colon == std::string_view::npos) return reject("group must be ADDR:PORT: " + std::string(text));
    host = text.substr(0, colon);
    port_text = text.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) {
      return reject("an IPv6 group needs brackets, [ADDR]:PORT: " + std::string(text));
    }
  }
  std::error_code ec;
  auto address = asio::ip::make_address(std::string(host), ec);
  if (ec) return reject("not an IP address: " + std::string(host));
  if (!address.is_multicast()) return reject("not a multicast group: " + std::string(host));
  unsigned port = 0;
  auto [end, port_ec] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (port_ec != std::errc{} || end != port_text.data() + port_text.size() || port == 0 || port > 65535) {
    return reject("not a port (1..65535): " + std::string(port_text));
  }
  return GroupEndpoint{address, static_cast<unsigned short>(port)};
}

asio::ip::udp::socket open_sender(asio::io_context& io, const GroupEndpoint& group, const SenderOptions& options) {
  const udp::endpoint destination(group.address, group.port);
  const bool v6 = group.address.is_v6();
  udp::socket socket(io);
  std::error_code ec;
  socket.open(destination.protocol(), ec);
  if (ec) fail(ec, "cannot open a UDP socket for " + group.to_string());

  const auto source = source_of(options.source, group);
  // For IPv4 the source address also picks the outgoing interface unless one is named.
  Interface itf =
      resolve_interface(options.interface.empty() && source && !v6 ? options.source : options.interface, v6);

  if (v6) {
    if (itf.index != 0) socket.set_option(asio::ip::multicast::outbound_interface(itf.index), ec);
  } else if (!options.interface.empty() || source) {
    set_ipv4_membership(socket, IP_MULTICAST_IF, nullptr, itf, ec);
  }
  if (ec) fail(ec, "cannot send on interface " + (options.interface.empty() ? options.source : options.interface));

  if (options.ttl < 0 || options.ttl > 255)
    fail(std::make_error_code(std::errc::invalid_argument), "ttl must be 0..255");
  socket.set_option(asio::ip::multicast::hops(options.ttl), ec);
  if (ec) fail(ec, "cannot set the multicast ttl");
  socket.set_option(asio::ip::multicast::enable_loopback(options.loopback), ec);
  if (ec) fail(ec, "cannot set multicast loopback");
  if (options.sndbuf > 0) {
    socket.set_option(asio::socket_base::send_buffer_size(options.sndbuf), ec);
    if (ec) fail(ec, "cannot set the send buffer size");
  }
  if (source) {
    socket.bind(udp::endpoint(*source, 0), ec);
    if (ec) fail(ec, "cannot bind to source " + options.source);
  }
  // A connected socket skips the route lookup on every send.
  socket.connect(destination, ec);
  if (ec) fail(ec, "cannot send to " + group.to_string());
  return socket;
}

asio::ip::udp::socket open_receiver(asio::io_context& io, const GroupEndpoint& group, const ReceiverOptions& options) {
  const bool v6 = group.address.is_v6();
  udp::socket socket(io);
  std::error_code ec;
  socket.open(v6 ? udp::v6() : udp::v4(), ec);
  if (ec) fail(ec, "cannot open a UDP socket for " + group.to_string());
  socket.set_option(asio::socket_base::reuse_address(true), ec);
  if (ec) fail(ec, "cannot set SO_REUSEADDR");
  if (options.rcvbuf > 0) {
    socket.set_option(asio::socket_base::receive_buffer_size(options.rcvbuf), ec);
    if (ec) fail(ec, "cannot set the receive buffer size");
  }
  const auto source = source_of(options.source, group);
  Interface itf = resolve_interface(options.interface, v6);
  if (v6) {
    // Only this socket's own groups, not every group some socket on the host joined.
#ifndef IPV6_MULTICAST_ALL
#define IPV6_MULTICAST_ALL 29
#endif
    int off = 0;
    // Best effort (Linux >= 4.20).
    setsockopt(socket.native_handle(), IPPROTO_IPV6, IPV6_MULTICAST_ALL, &off, sizeof off);
    socket.bind(udp::endpoint(udp::v6(), group.port), ec);
  } else {
    // Binding to the group address filters out other groups on the same port.
    socket.bind(udp::endpoint(group.address, group.port), ec);
  }
  if (ec) fail(ec, "cannot bind to port " + std::to_string(group.port));
  if (source) {
    join_source_group(socket, group.address, *source, itf, ec);
  } else if (v6) {
    socket.set_option(asio::ip::multicast::join_group(group.address.to_v6(), itf.index), ec);
  } else {
    const auto group_v4 = group.address.to_v4();
    set_ipv4_membership(socket, IP_ADD_MEMBERSHIP, &group_v4, itf, ec);
  }
  if (ec) {
    fail(ec, "cannot join " + group.address.to_string() + (source ? " from " + options.source : std::string()) +
                 (options.interface.empty() ? std::string() : " on " + options.interface));
  }
  return socket;
}

}  // namespace meshcast::common
