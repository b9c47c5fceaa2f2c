// Guards group parsing ("ADDR:PORT", "[V6]:PORT", multicast only) and the loopback socket set-up behind --group.
#include "common/multicast.hpp"

#include <poll.h>
#include <unistd.h>

#include <optional>
#include <system_error>

#include <gtest/gtest.h>

using meshcast::common::parse_group;

TEST(MulticastTest, ParsesIpv4AndIpv6Groups) {
  std::string error;
  auto v4 = parse_group("239.255.0.1:5000", &error);
  ASSERT_TRUE(v4) << error;
  EXPECT_EQ(v4->address.to_string(), "239.255.0.1");
  EXPECT_EQ(v4->port, 5000);
  EXPECT_EQ(v4->to_string(), "239.255.0.1:5000");
  auto v6 = parse_group("[ff15::1]:6000", &error);
  ASSERT_TRUE(v6) << error;
  EXPECT_TRUE(v6->address.is_v6());
  EXPECT_EQ(v6->port, 6000);
  EXPECT_EQ(v6->to_string(), "[ff15::1]:6000");
}

TEST(MulticastTest, RejectsWhatIsNotAMulticastGroup) {
  for (const char* bad : {"10.0.0.1:5000", "239.255.0.1", "239.255.0.1:0", "239.255.0.1:70000", "239.255.0.1:x",
                          "ff15::1:5000", "[ff15::1]", "[2001:db8::1]:5000", "host:5000", ""}) {
    std::string error;
    EXPECT_FALSE(parse_group(bad, &error)) << bad;
    EXPECT_FALSE(error.empty()) << bad;
  }
  EXPECT_FALSE(parse_group("10.0.0.1:5000", nullptr));
}

namespace {

std::optional<std::string> receive_text(asio::ip::udp::socket& socket, int timeout_ms) {
  pollfd p{socket.native_handle(), POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
  char buffer[256];
  const auto n = recv(socket.native_handle(), buffer, sizeof buffer, 0);
  if (n < 0) return std::nullopt;
  return std::string(buffer, static_cast<std::size_t>(n));
}

}  // namespace

// Several receivers on one host share a port; a receiver of another group on that port hears nothing.
TEST(MulticastLoopbackTest, ReceiversShareAPortAndKeepToTheirGroup) {
  using namespace meshcast::common;
  const std::string port = std::to_string(40000 + getpid() % 20000);
  const std::string octet = std::to_string(getpid() % 250);
  auto group = parse_group("239.255." + octet + ".201:" + port, nullptr);
  auto other = parse_group("239.255." + octet + ".202:" + port, nullptr);
  ASSERT_TRUE(group && other);
  asio::io_context io;
  auto a = open_receiver(io, *group, {"127.0.0.1", 0, ""});
  auto b = open_receiver(io, *group, {"lo", 1 << 20, ""});
  auto c = open_receiver(io, *other, {"127.0.0.1", 0, ""});
  auto sender = open_sender(io, *group, {"127.0.0.1", 1, true, "", 0});
  sender.send(asio::buffer(std::string("hello")));
  EXPECT_EQ(receive_text(a, 5000), "hello");
  EXPECT_EQ(receive_text(b, 5000), "hello");
  EXPECT_EQ(receive_text(c, 200), std::nullopt);
}

// A source-specific join hears its sender alone: 127.0.0.2 is on lo as well, so a second sender
// bound there sends to the same group on the same interface.
TEST(MulticastLoopbackTest, ASourceSpecificReceiverHearsOnlyThatSource) {
  using namespace meshcast::common;
  const std::string port = std::to_string(40000 + (getpid() + 7) % 20000);
  auto group = parse_group("239.255." + std::to_string(getpid() % 250) + ".203:" + port, nullptr);
  ASSERT_TRUE(group);
  asio::io_context io;
  auto from_one = open_receiver(io, *group, {"127.0.0.1", 0, "127.0.0.1"});
  auto from_two = open_receiver(io, *group, {"lo", 0, "127.0.0.2"});
  auto from_any = open_receiver(io, *group, {"127.0.0.1", 0, ""});
  auto one = open_sender(io, *group, {"127.0.0.1", 1, true, "127.0.0.1", 0});
  auto two = open_sender(io, *group, {"127.0.0.1", 1, true, "127.0.0.2", 0});
  one.send(asio::buffer(std::string("one")));
  two.send(asio::buffer(std::string("two")));
  EXPECT_EQ(receive_text(from_one, 5000), "one");
  EXPECT_EQ(receive_text(from_two, 5000), "two");
  EXPECT_EQ(receive_text(from_any, 5000), "one");
  EXPECT_EQ(receive_text(from_any, 5000), "two");
  EXPECT_EQ(receive_text(from_one, 200), std::nullopt);
  EXPECT_EQ(receive_text(from_two, 200), std::nullopt);
}

TEST(MulticastTest, ASourceIsAUnicastAddressOfTheGroupsFamily) {
  using namespace meshcast::common;
  const auto v4 = parse_group("239.255.0.1:5000", nullptr);
  const auto v6 = parse_group("[ff15::1]:5000", nullptr);
  ASSERT_TRUE(v4 && v6);
  EXPECT_EQ(parse_source("192.0.2.7", *v4, nullptr), asio::ip::make_address("192.0.2.7"));
  EXPECT_EQ(parse_source("2001:db8::7", *v6, nullptr), asio::ip::make_address("2001:db8::7"));
  const std::pair<const char*, const char*> rejected[] = {
      {"host.example", "not a source address: host.example"},
      {"239.255.0.2", "a source is a sender's unicast address: 239.255.0.2"},
      {"0.0.0.0", "a source is a sender's unicast address: 0.0.0.0"},
      {"2001:db8::7", "source 2001:db8::7 is not of the group's family (239.255.0.1:5000)"}};
  for (const auto& [text, why] : rejected) {
    std::string error;
    EXPECT_FALSE(parse_source(text, *v4, &error)) << text;
    EXPECT_EQ(error, why);
  }
  EXPECT_FALSE(parse_source("192.0.2.7", *v6, nullptr));
  asio::io_context io;
  EXPECT_THROW(open_receiver(io, *v4, {"127.0.0.1", 0, "ff15::1"}), std::system_error);
}

TEST(MulticastLoopbackTest, ClearErrorsForBadInterfaces) {
  using namespace meshcast::common;
  auto group = parse_group("239.255.9.9:5000", nullptr);
  ASSERT_TRUE(group);
  asio::io_context io;
  try {
    open_receiver(io, *group, {"no-such-if0", 0, ""});
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-if0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_sender(io, *group, {"10.255.255.254", 1, true, "", 0}), std::system_error);
  EXPECT_THROW(open_sender(io, *group, {"", 1, true, "::1", 0}), std::system_error);  // wrong family
}
