// client::Receiver's rejoin: a fresh socket that cannot be had (the interface still missing)
// is one warning while it lasts and one line when one is had, not a warning per attempt.
#include "client/receiver.hpp"

#include <gtest/gtest.h>

#include <cerrno>
#include <string>
#include <system_error>
#include <vector>

#include <asio/io_context.hpp>

#include "tests/support/log_capture.hpp"

namespace {

using meshcast::client::Receiver;
using meshcast::testing::LogCapture;

asio::ip::udp::socket loopback_socket(asio::io_context& io) {
  return asio::ip::udp::socket(io, asio::ip::udp::endpoint(asio::ip::address_v4::loopback(), 0));
}

TEST(Receiver, ARejoinThatKeepsFailingIsOneWarningAndOneLineWhenItWorks) {
  LogCapture log;
  asio::io_context io;
  int attempts = 0;
  Receiver receiver(loopback_socket(io), [](auto) {}, [&] {
    if (++attempts <= 4) throw std::system_error(ENODEV, std::system_category(), "join");
    return loopback_socket(io);
  });
  for (int i = 0; i < 5; ++i) {
    receiver.reopen();
    io.poll();
    io.restart();
  }
  receiver.stop();
  io.poll();
  EXPECT_EQ(attempts, 5);
  EXPECT_EQ(receiver.reopens(), 1u);
  EXPECT_EQ(log.lines(), (std::vector<std::string>{
                             "warning: rejoin: cannot open and join a fresh socket: join: No such device; the old "
                             "one stays",
                             "info: rejoin: a fresh socket joined after 4 failures",
                         }));
}

}  // namespace
