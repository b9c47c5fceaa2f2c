// The socket side of meshcast-client: reads datagrams off the joined multicast socket in
// batches (recvmmsg) and hands each to a sink on the socket thread, which must not block.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <sys/socket.h>

#include <asio/ip/udp.hpp>

#include "common/repeated_failure.hpp"

namespace meshcast::client {

using DatagramSink = std::function<void(std::span<const std::uint8_t>)>;

// Reads with recvmmsg when the socket is readable; SO_RXQ_OVFL reports the kernel's drops.
class Receiver {
 public:
  Receiver(asio::ip::udp::socket socket, DatagramSink sink);

  void start() { do_receive(); }
  void stop();

  std::uint64_t datagrams() const { return datagrams_.load(std::memory_order_relaxed); }
  // Datagrams the kernel dropped because the socket buffer was full.
  std::uint64_t kernel_drops() const { return kernel_drops_.load(std::memory_order_relaxed); }
  // The receive buffer the kernel actually granted (bytes).
  int receive_buffer() const;

 private:
  void do_receive();
  void on_readable(const std::error_code& error);
  std::size_t read_batch();

  static constexpr std::size_t kBatch = 32;
  static constexpr std::size_t kMaxDatagram = 65536;

  asio::ip::udp::socket socket_;
  DatagramSink sink_;
  std::vector<std::uint8_t> buffers_;  // kBatch × kMaxDatagram
  std::array<mmsghdr, kBatch> messages_{};
  std::array<iovec, kBatch> iovecs_{};
  std::array<std::array<char, CMSG_SPACE(sizeof(std::uint32_t))>, kBatch> controls_{};
  std::atomic<std::uint64_t> datagrams_{0};
  std::atomic<std::uint64_t> kernel_drops_{0};
  // A socket error: logged when it starts, at most once a minute after, and when it ends.
  common::RepeatedFailure receive_failure_{"receive", "receiving again", std::chrono::minutes(1)};
  bool stopped_ = false;
};

}  // namespace meshcast::client
