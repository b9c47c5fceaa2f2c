// bench_server: the paced sender on loopback multicast with one core. Prints the highest
// send rate (target >= 1 Gbit/s) beside a raw sendmmsg loop, the CPU used at 10 Mbit/s
// (target <= 2% of a core), and the worst 1 s window of the achieved rate at 1-200 Mbit/s.
#include <sched.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>

#include "bench/support/bench_cli.hpp"
#include "common/multicast.hpp"
#include "proto/packetizer.hpp"
#include "server/carousel.hpp"
#include "server/sender.hpp"

namespace {

using namespace meshcast;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) / 1e6; };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

proto::Stream synthetic_stream(std::size_t n) {
  proto::Stream s;
  s.model_name = "bench";
  s.box = {{-1, -1, -1}, {1, 1, 1}};
  s.chunk_size = 1000;
  const std::uint32_t top = (1u << 16) - 1;
  s.base.positions = {{0, 0, 0}, {top, 0, 0}, {0, top, 0}, {0, 0, top}};
  s.base.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  s.base.feature_vertex = {false, false, false, false};
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> coord(0, top);
  for (std::size_t i = 0; i < n; ++i) s.vertices.push_back({{coord(rng), coord(rng), coord(rng)}, false});
  return s;
}

common::GroupEndpoint bench_group() {
  std::string error;
  return *common::parse_group("239.255.201.1:" + std::to_string(30000 + getpid() % 20000), &error);
}

common::SenderOptions loopback_options() {
  common::SenderOptions options;
  options.interface = "127.0.0.1";
  return options;
}

struct Run {
  double wire_bps = 0;       // achieved, IP + UDP headers counted
  double cpu_fraction = 0;   // of one core
  double datagrams_per_s = 0;
  double worst_window = 0;   // largest |rate/target - 1| over 1 s windows
};

// The real Sender at `rate` for `duration`, sampled every second.
Run run_sender(const std::shared_ptr<const server::Carousel>& carousel, std::uint64_t rate,
               std::chrono::milliseconds duration) {
  asio::io_context io;
  auto socket = common::open_sender(io, bench_group(), loopback_options());
  server::SenderSettings settings;
  settings.rate_bps = rate;
  auto sender = server::Sender::create(io, std::move(socket), carousel, settings);
  auto wire = [&] { return sender->stats().bytes + sender->stats().datagrams * server::kIpv4UdpOverhead; };

  Run run;
  asio::steady_timer sampler(io);
  std::uint64_t last_wire = 0;
  auto last_at = Clock::now();
  int windows = 0;
  std::function<void()> sample = [&] {
    sampler.expires_after(1s);
    sampler.async_wait([&](const std::error_code& ec) {
      if (ec) return;
      const auto now = Clock::now();
      const auto w = wire();
      // The first window holds the start-up burst; it is not steady state.
      if (windows++ > 0) {
        const double bps =
            static_cast<double>(w - last_wire) * 8 / std::chrono::duration<double>(now - last_at).count();
        run.worst_window = std::max(run.worst_window, std::abs(bps / static_cast<double>(rate) - 1));
      }
      last_wire = w;
      last_at = now;
      sample();
    });
  };
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();
  sender->start();
  sample();
  io.run_for(duration);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = cpu_seconds() - cpu0;
  sender->stop();
  sampler.cancel();
  run.wire_bps = static_cast<double>(wire()) * 8 / wall;
  run.datagrams_per_s = static_cast<double>(sender->stats().datagrams) / wall;
  run.cpu_fraction = cpu / wall;
  return run;
}

// Baseline: the same datagrams in sendmmsg batches of 32 as fast as the kernel takes them.
Run run_raw(const server::Carousel& carousel, std::chrono::milliseconds duration) {
  asio::io_context io;
  auto socket = common::open_sender(io, bench_group(), loopback_options());
  const auto& cycle = carousel.cycle();
  constexpr std::size_t kBatch = 32;
  std::vector<mmsghdr> messages(kBatch);
  std::vector<iovec> iovecs(kBatch);
  std::uint64_t bytes = 0;
  std::uint64_t datagrams = 0;
  std::size_t next = 0;
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < duration) {
    for (std::size_t i = 0; i < kBatch; ++i) {
      const auto& d = cycle[next];
      next = (next + 1) % cycle.size();
      iovecs[i] = {const_cast<std::uint8_t*>(d.data()), d.size()};
      messages[i] = {};
      messages[i].msg_hdr.msg_iov = &iovecs[i];
      messages[i].msg_hdr.msg_iovlen = 1;
    }
    const int n = sendmmsg(socket.native_handle(), messages.data(), kBatch, 0);
    for (int i = 0; i < n; ++i) {
      bytes += messages[static_cast<std::size_t>(i)].msg_len + server::kIpv4UdpOverhead;
      ++datagrams;
    }
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  Run run;
  run.wire_bps = static_cast<double>(bytes) * 8 / wall;
  run.datagrams_per_s = static_cast<double>(datagrams) / wall;
  run.cpu_fraction = (cpu_seconds() - cpu0) / wall;
  return run;
}

// Baseline for the CPU figure: an empty steady_timer loop with the Sender's wake-ups per
// second, which is what the machine charges for waking at all.
double idle_timer_cpu(std::chrono::nanoseconds period, std::chrono::milliseconds duration) {
  asio::io_context io;
  asio::steady_timer timer(io);
  auto next = Clock::now();
  std::function<void()> tick = [&] {
    next += period;
    timer.expires_at(next);
    timer.async_wait([&](const std::error_code& ec) {
      if (!ec) tick();
    });
  };
  const double cpu0 = cpu_seconds();
  const auto t0 = Clock::now();
  tick();
  io.run_for(duration);
  return (cpu_seconds() - cpu0) / std::chrono::duration<double>(Clock::now() - t0).count();
}

int benchmark() {
  // One core: the figures are per core, and the other core stays free for the kernel's softirqs.
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(0, &one);
  sched_setaffinity(0, sizeof one, &one);

  const auto packets = proto::packetize(synthetic_stream(200'000), 1200);
  auto carousel = std::make_shared<const server::Carousel>(packets, 4, 10'000'000);
  std::printf("bench_server: %zu datagrams per cycle, %.1f kB, 1200-byte packets, loopback multicast, one core\n\n",
              carousel->cycle().size(), static_cast<double>(carousel->bytes_per_cycle()) / 1e3);

  const auto raw = run_raw(*carousel, 3s);
  const auto unlimited = run_sender(carousel, 100'000'000'000ull, 3s);
  std::printf("%-34s %12s %14s %10s %s\n", "highest send rate", "Gbit/s", "datagrams/s", "cpu", "target");
  std::printf("%-34s %12.2f %14.0f %9.0f%% %s\n", "  baseline: raw sendmmsg loop", raw.wire_bps / 1e9,
              raw.datagrams_per_s, raw.cpu_fraction * 100, "");
  std::printf("%-34s %12.2f %14.0f %9.0f%% >= 1 Gbit/s: %s\n", "  meshcast Sender, no rate limit",
              unlimited.wire_bps / 1e9, unlimited.datagrams_per_s, unlimited.cpu_fraction * 100,
              unlimited.wire_bps >= 1e9 ? "met" : "MISSED");

  std::printf("\n%-34s %12s %14s %10s %s\n", "paced", "Mbit/s", "worst 1s win", "cpu", "target");
  {
    // The Sender wakes once per burst: at 10 Mbit/s, four 1228-byte datagrams.
    const auto burst = server::default_burst_bytes(10'000'000, 1228);
    const auto period = std::chrono::nanoseconds(burst * 8 * 1'000'000'000ull / 10'000'000);
    std::printf("%-34s %12s %14s %9.2f%% (%.0f wake-ups/s)\n", "  baseline: empty timer loop", "", "",
                idle_timer_cpu(period, 4s) * 100, 1e9 / static_cast<double>(period.count()));
  }
  for (std::uint64_t rate : {1'000'000ull, 10'000'000ull, 50'000'000ull, 200'000'000ull}) {
    const auto run = run_sender(carousel, rate, rate < 5'000'000 ? 6s : 4s);
    char label[64];
    std::snprintf(label, sizeof label, "  at %llu Mbit/s", static_cast<unsigned long long>(rate / 1'000'000));
    std::printf("%-34s %12.3f %13.2f%% %9.2f%% window within 2%%: %s", label, run.wire_bps / 1e6,
                run.worst_window * 100, run.cpu_fraction * 100, run.worst_window <= 0.02 ? "met" : "MISSED");
    if (rate == 10'000'000) std::printf("; cpu <= 2%% of a core: %s", run.cpu_fraction <= 0.02 ? "met" : "MISSED");
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_server: the paced sender on loopback multicast with one core: the highest send rate beside "
               "a raw sendmmsg loop, the CPU used at 10 Mbit/s, and the worst 1 s window of the achieved rate at "
               "1-200 Mbit/s",
               "bench_server"};
  return meshcast::bench::run_bench(app, argc, argv, [] { return benchmark(); });
}
