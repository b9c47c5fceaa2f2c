// The paced sender: repeats a carousel's prebuilt datagrams on a connected multicast
// socket (forever, or a set number of cycles), timed by a steady_timer and the token
// bucket; counts what it does.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <string>

#include <sys/socket.h>

#include <asio/io_context.hpp>
#include <asio/ip/udp.hpp>
#include <asio/steady_timer.hpp>

#include "common/repeated_failure.hpp"
#include "server/carousel.hpp"
#include "server/pacer.hpp"
#include "server/sender_stats.hpp"

namespace meshcast::server {

struct SenderSettings {
  std::string name = "main";      // the channel's, for the log
  std::uint64_t rate_bps = 10'000'000;
  std::size_t header_overhead = kIpv4UdpOverhead;
  std::uint64_t burst_bytes = 0;  // 0: default_burst_bytes(); also how much goes per wake-up
  // Credit a late wake-up may still claim; beyond it, a stall costs rate (see Pacer).
  std::chrono::microseconds catch_up = std::chrono::milliseconds(20);
  double drop = 0;                // fraction of datagrams dropped before sending
  std::uint64_t seed = 1;         // of the drop pattern
  std::uint64_t cycles = 0;       // stop after this many complete cycles; 0: never
};

// Opens the channel's socket anew (throws std::system_error).
using SocketFactory = std::function<asio::ip::udp::socket()>;

class Sender : public std::enable_shared_from_this<Sender> {
 public:
  // Call start() to begin; the shared_ptr keeps the sender alive while a timer is pending.
  // `on_finished` runs on the io thread once settings.cycles cycles have gone out.
  // `reopen`, if given, replaces the socket while sends fail, at most once per kReopenEvery:
  // a socket keeps the index of the interface it was opened on, so once that interface is
  // deleted and made again (a VPN's tun, a USB adapter) it fails for good (ENODEV).
  static std::shared_ptr<Sender> create(asio::io_context& io, asio::ip::udp::socket socket,
                                        std::shared_ptr<const Carousel> carousel, const SenderSettings& settings,
                                        std::function<void()> on_finished = {}, SocketFactory reopen = {});
  void start();  // a no-op once finished
  void stop();
  bool finished() const { return settings_.cycles != 0 && stats_.cycles >= settings_.cycles; }

  const SenderStats& stats() const { return stats_; }
  const Carousel& carousel() const { return *carousel_; }

 private:
  Sender(asio::io_context& io, asio::ip::udp::socket socket, std::shared_ptr<const Carousel> carousel,
         const SenderSettings& settings, std::function<void()> on_finished, SocketFactory reopen);
  void do_send();
  void flush(std::size_t count);
  void advance();
  void reopen_if_due();

  static constexpr std::size_t kBatch = 32;  // datagrams per sendmmsg
  static constexpr std::chrono::seconds kReopenEvery{1};

  asio::ip::udp::socket socket_;
  asio::steady_timer timer_;
  std::shared_ptr<const Carousel> carousel_;
  SenderSettings settings_;
  std::function<void()> on_finished_;
  SocketFactory reopen_;
  std::chrono::steady_clock::time_point reopened_at_{};
  Pacer pacer_;
  std::mt19937_64 rng_;
  std::bernoulli_distribution drop_;
  std::size_t next_ = 0;  // position in the cycle
  bool stopped_ = true;
  SenderStats stats_;
  common::RepeatedFailure send_failure_;
  std::array<mmsghdr, kBatch> messages_{};
  std::array<iovec, kBatch> iovecs_{};
};

}  // namespace meshcast::server
