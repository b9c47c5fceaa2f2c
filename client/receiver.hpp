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
// Opens and joins the socket anew (throws std::system_error).
using SocketFactory = std::function<asio::ip::udp::socket()>;

// Reads with recvmmsg when the socket is readable; SO_RXQ_OVFL reports the kernel's drops.
class Receiver {
 public:
  Receiver(asio::ip::udp::socket socket, DatagramSink sink, SocketFactory reopen = {});

  void start() { do_receive(); }
  void stop();
  // From any thread: the socket thread replaces the socket by a fresh one from `reopen`
  // (none given: nothing happens). An interface that is deleted and made again (a VPN's tun,
  // a USB adapter) takes the socket's membership with it, and nothing joins it back.
  void reopen();
  std::uint64_t reopens() const { return reopens_.load(std::memory_order_relaxed); }

  std::uint64_t datagrams() const { return datagrams_.load(std::memory_order_relaxed); }
  // Datagrams the kernel dropped because the socket buffer was full.
  std::uint64_t kernel_drops() const { return kernel_drops_.load(std::memory_order_relaxed); }
  // The receive buffer the kernel actually granted (bytes).
  int receive_buffer() const;

 private:
  void do_receive();
  void on_readable(const std::error_code& error);
  std::size_t read_batch();
  void count_kernel_drops();  // asks the kernel to report them on socket_

  static constexpr std::size_t kBatch = 32;
  static constexpr std::size_t kMaxDatagram = 65536;

  asio::ip::udp::socket socket_;
  // The socket's, kept apart: reopen() posts from another thread while socket_ may be replaced.
  const asio::any_io_executor executor_;
  DatagramSink sink_;
  SocketFactory reopen_;
  std::vector<std::uint8_t> buffers_;  // kBatch × kMaxDatagram
  std::array<mmsghdr, kBatch> messages_{};
  std::array<iovec, kBatch> iovecs_{};
  std::array<std::array<char, CMSG_SPACE(sizeof(std::uint32_t))>, kBatch> controls_{};
  std::atomic<std::uint64_t> datagrams_{0};
  std::atomic<std::uint64_t> kernel_drops_{0};
  std::uint64_t earlier_sockets_drops_ = 0;  // SO_RXQ_OVFL counts per socket
  std::uint32_t socket_drops_ = 0;
  std::atomic<std::uint64_t> reopens_{0};
  // A socket error: logged when it starts, at most once a minute after, and when it ends.
  common::RepeatedFailure receive_failure_{"receive", "receiving again", std::chrono::minutes(1)};
  // A rejoin that fails (the interface still missing) comes back every 30 s while the
  // broadcast is quiet: logged when it starts, at most every 5 minutes after, and when it ends.
  common::RepeatedFailure reopen_failure_{"rejoin", "a fresh socket joined", std::chrono::minutes(5)};
  bool stopped_ = false;
};

}  // namespace meshcast::client
