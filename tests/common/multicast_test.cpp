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
  auto a = open_receiver(io, *group, {"127.0.0.1", 0});
  auto b = open_receiver(io, *group, {"lo", 1 << 20});
  auto c = open_receiver(io, *other, {"127.0.0.1", 0});
  auto sender = open_sender(io, *group, {"127.0.0.1", 1, true, "", 0});
  sender.send(asio::buffer(std::string("hello")));
  EXPECT_EQ(receive_text(a, 5000), "hello");
  EXPECT_EQ(receive_text(b, 5000), "hello");
  EXPECT_EQ(receive_text(c, 200), std::nullopt);
}

TEST(MulticastLoopbackTest, ClearErrorsForBadInterfaces) {
  using namespace meshcast::common;
  auto group = parse_group("239.255.9.9:5000", nullptr);
  ASSERT_TRUE(group);
  asio::io_context io;
  try {
    open_receiver(io, *group, {"no-such-if0", 0});
    FAIL() << "no error";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-if0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_sender(io, *group, {"10.255.255.254", 1, true, "", 0}), std::system_error);
  EXPECT_THROW(open_sender(io, *group, {"", 1, true, "::1", 0}), std::system_error);  // wrong family
}
