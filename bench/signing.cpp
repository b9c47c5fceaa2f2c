// bench_signing: what Ed25519 signatures cost (issue 9). Prints the bytes a signature costs
// per packet and per vertex beside the unsigned figure, signatures verified per second on
// one core, and the highest stream rate a verifying client's session sustains, measured
// beside the same session push without verification in the same run: on the first cycle
// (every datagram new) and on later ones (every datagram a copy, answered unverified).
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "bench/support/bench_cli.hpp"
#include "client/session.hpp"
#include "common/signing.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/vertex_packet.hpp"
#include "server/carousel.hpp"
#include "tests/support/grid_base.hpp"

namespace {

using namespace meshcast;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kPacketSize = proto::kDefaultPacketSize;  // 1200
constexpr std::size_t kIpv4Udp = server::kIpv4UdpOverhead;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A grid base mesh and `n` random stream vertices: only the session's push is timed, which
// does not look at the geometry.
proto::Stream synthetic_stream(std::size_t n) {
  proto::Stream s;
  s.model_name = "bench";
  s.box = {{0, 0, 0}, {1, 1, 1}};
  s.quant_bits = 16;
  s.chunk_size = 2000;
  s.base = meshcast::testing::grid_base(30);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::uint32_t> coord(0, 65535);
  for (std::size_t i = 0; i < n; ++i) s.vertices.push_back({{coord(rng), coord(rng), coord(rng)}, i % 9 == 0});
  return s;
}

void print_packet_cost() {
  std::printf("== bytes a signature costs (%zu-byte datagrams, B = 16)\n", kPacketSize);
  std::printf("signature trailer: %zu bytes per datagram = %.2f%% of %zu bytes\n", proto::kSignatureSize,
              100.0 * static_cast<double>(proto::kSignatureSize) / static_cast<double>(kPacketSize), kPacketSize);
  const std::size_t plain = proto::vertices_per_packet(kPacketSize, 16);
  const std::size_t signed_ = proto::vertices_per_packet(kPacketSize - proto::kSignatureSize, 16);
  auto datagram = [](std::size_t c) {
    return proto::kHeaderSize + proto::kVertexPacketHeaderSize + (c + 7) / 8 + (3 * c * 16 + 7) / 8 +
           proto::kTrailerSize;
  };
  const double plain_bytes = static_cast<double>(datagram(plain));
  const double signed_bytes = static_cast<double>(datagram(signed_) + proto::kSignatureSize);
  std::printf("%-10s %9s %10s %14s %20s\n", "", "vertices", "datagram", "B/vertex UDP", "B/vertex +IPv4/UDP");
  std::printf("%-10s %9zu %10.0f %14.2f %20.2f\n", "unsigned", plain, plain_bytes, plain_bytes / plain,
              (plain_bytes + kIpv4Udp) / plain);
  std::printf("%-10s %9zu %10.0f %14.2f %20.2f\n", "signed", signed_, signed_bytes, signed_bytes / signed_,
              (signed_bytes + kIpv4Udp) / signed_);
  std::printf("signing costs %+.1f%% bytes per vertex (counting IPv4/UDP headers)\n\n",
              100.0 * ((signed_bytes + kIpv4Udp) / signed_ / ((plain_bytes + kIpv4Udp) / plain) - 1));
}

void print_verify_rate() {
  const auto key = common::SigningKey::generate();
  const common::Verifier verifier(key.public_key());
  std::vector<std::uint8_t> payload(kPacketSize - proto::kHeaderSize - proto::kTrailerSize - proto::kSignatureSize);
  std::mt19937 rng(1);
  for (auto& b : payload) b = static_cast<std::uint8_t>(rng());
  auto d = proto::frame({proto::PacketType::vertices, proto::flags::signed_packet, 1, 0}, payload);
  key.seal(d);
  const auto f = proto::unframe(d);
  std::printf("== signatures, one core, %zu-byte datagrams\n", d.size());
  for (const bool sign : {true, false}) {
    std::size_t n = 0, ok = 0;
    std::uint8_t sink = 0;  // keeps the signing loop from being optimised away
    const auto start = Clock::now();
    while (seconds_since(start) < 1.0) {
      for (int i = 0; i < 256; ++i, ++n) {
        if (sign) {
          sink = static_cast<std::uint8_t>(sink ^ key.sign(f->signed_bytes)[0]);
          ++ok;
        } else {
          ok += verifier.verify(f->signed_bytes, f->signature);
        }
      }
    }
    if (sink == 1) std::printf(" ");
    const double rate = static_cast<double>(n) / seconds_since(start);
    std::printf("%-9s %10.0f per second (%.1f us each)%s\n", sign ? "signed" : "verified", rate, 1e6 / rate,
                ok == n ? "" : "  (SOME FAILED)");
  }
  std::printf("\n");
}

// Pushes the cycle through fresh sessions for at least `seconds`; returns datagrams per second.
double push_rate(const std::vector<std::vector<std::uint8_t>>& cycle, const client::SessionOptions& options,
                 double seconds, std::uint64_t* accepted) {
  std::uint64_t pushed = 0;
  const auto start = Clock::now();
  do {
    client::Session session(options);
    for (const auto& d : cycle) session.push(d);
    pushed += cycle.size();
    *accepted = session.counters().packets_accepted;
  } while (seconds_since(start) < seconds);
  return static_cast<double>(pushed) / seconds_since(start);
}

// One session takes the cycle once, untimed; then it is pushed again for at least `seconds`,
// all copies. Returns datagrams per second.
double copies_rate(const std::vector<std::vector<std::uint8_t>>& cycle, const client::SessionOptions& options,
                   double seconds) {
  client::Session session(options);
  for (const auto& d : cycle) session.push(d);
  std::uint64_t pushed = 0;
  const auto start = Clock::now();
  do {
    for (const auto& d : cycle) session.push(d);
    pushed += cycle.size();
  } while (seconds_since(start) < seconds);
  return static_cast<double>(pushed) / seconds_since(start);
}

void print_stream_rate() {
  const auto stream = synthetic_stream(400'000);
  const auto key = common::SigningKey::generate();
  const auto packets = proto::packetize(stream, kPacketSize - proto::kSignatureSize);
  const server::Carousel carousel(packets, 4, 100'000'000, kIpv4Udp,
                                  [&](std::span<std::uint8_t> d) { key.seal(d); });
  const auto& cycle = carousel.cycle();
  const double bytes_per_datagram =
      static_cast<double>(carousel.wire_bytes_per_cycle()) / static_cast<double>(cycle.size());
  std::printf("== a verifying client's session, one core: one cycle of %zu signed datagrams (%zu stream vertices)\n",
              cycle.size(), stream.vertices.size());
  client::SessionOptions plain;
  client::SessionOptions verifying;
  verifying.verifier = std::make_shared<const common::Verifier>(key.public_key());
  std::uint64_t accepted_plain = 0, accepted_verifying = 0;
  // Interleaved rounds of at least 0.5 s, best of each, so both see the same machine load.
  double rate_plain = 0, rate_verifying = 0, copies_plain = 0, copies_verifying = 0;
  for (int round = 0; round < 3; ++round) {
    rate_plain = std::max(rate_plain, push_rate(cycle, plain, 0.5, &accepted_plain));
    rate_verifying = std::max(rate_verifying, push_rate(cycle, verifying, 0.5, &accepted_verifying));
    copies_plain = std::max(copies_plain, copies_rate(cycle, plain, 0.5));
    copies_verifying = std::max(copies_verifying, copies_rate(cycle, verifying, 0.5));
  }
  auto mbit = [&](double datagrams) { return datagrams * bytes_per_datagram * 8 / 1e6; };
  std::printf("%-26s %12s %16s %10s\n", "", "datagrams/s", "Mbit/s (wire)", "accepted");
  std::printf("%-26s %12.0f %16.0f %10llu\n", "push without verification", rate_plain, mbit(rate_plain),
              static_cast<unsigned long long>(accepted_plain));
  std::printf("%-26s %12.0f %16.0f %10llu\n", "push with verification", rate_verifying, mbit(rate_verifying),
              static_cast<unsigned long long>(accepted_verifying));
  std::printf("%-26s %12.0f %16.0f %10s\n", "later cycles, unverified", copies_plain, mbit(copies_plain), "0");
  std::printf("%-26s %12.0f %16.0f %10s\n", "later cycles, verifying", copies_verifying, mbit(copies_verifying), "0");
  std::printf("verification leaves %.1f%% of the session's throughput; the highest stream rate a verifying client\n"
              "sustains on one core is about %.0f Mbit/s (the session alone; the rebuild runs on another thread)\n",
              100.0 * rate_verifying / rate_plain, mbit(rate_verifying));
  std::printf("on later cycles, copies are not verified again: %.1f%% of the unverified throughput, %.0f Mbit/s\n",
              100.0 * copies_verifying / copies_plain, mbit(copies_verifying));
}

int benchmark() {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(0, &one);
  sched_setaffinity(0, sizeof one, &one);  // "one core", as the figures say
  print_packet_cost();
  print_verify_rate();
  print_stream_rate();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_signing: what Ed25519 signatures cost: bytes per packet and per vertex, verifications per "
               "second on one core, and the stream rate a verifying session sustains beside an unverified one",
               "bench_signing"};
  return meshcast::bench::run_bench(app, argc, argv, [] { return benchmark(); });
}
