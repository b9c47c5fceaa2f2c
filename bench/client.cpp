// bench_client (issue 6): meshcast-server at 100 Mbit/s on loopback streams a >= 1M-vertex
// model (armadillo.off, Loop-subdivided 3x, prepared once and cached); meshcast-client must
// keep up: no queue drops, no kernel drops, time to complete within 10% of the cycle time.
// Beside it, in the same run, the baseline: the same client with a region of interest that
// discards every vertex, i.e. the socket, session and queue without the engine; and the
// client with --early in-turn (it tunes in wherever the cycle is, as the default one does);
// and the client as its systemd unit and the docker demo run it, with glibc's malloc asking
// for transparent huge pages (kHugePages).
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "bench/support/bench_cli.hpp"
#include "bench/support/loop_subdivided.hpp"
#include "common/cli_units.hpp"
#include "common/mesh_io.hpp"
#include "common/stream_file_io.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/stream_file.hpp"
#include "server/carousel.hpp"
#include "server/decompose/decomposer.hpp"
#include "../tests/child_process.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using meshcast::geometry::Mesh;

constexpr std::uint64_t kRate = 100'000'000;
constexpr const char* kGroup = "239.255.77.7";
constexpr int kPort = 23777;

using meshcast::testing::ChildProcess;

// Sum of the drops column of /proc/net/udp for sockets bound to our port.
std::uint64_t proc_udp_drops() {
  std::ifstream in("/proc/net/udp");
  std::string line;
  std::getline(in, line);  // header
  char port_hex[8];
  std::snprintf(port_hex, sizeof port_hex, "%04X", kPort);
  std::uint64_t drops = 0;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::vector<std::string> f((std::istream_iterator<std::string>(fields)), std::istream_iterator<std::string>());
    if (f.size() < 13) continue;
    const auto colon = f[1].find(':');
    if (colon == std::string::npos || f[1].substr(colon + 1) != port_hex) continue;
    drops += std::stoull(f[12]);
  }
  return drops;
}

meshcast::proto::Stream large_stream(const std::string& data, const fs::path& cache) {
  if (fs::exists(cache)) {
    // A cache made under other flip parameters (they shape the decomposition and the
    // client's flips) would measure the old engine: make it anew.
    auto load = meshcast::common::read_stream_file(cache.string());
    if (load.ok() && load.stream.flip == meshcast::server::DecomposeOptions{}.flip) return std::move(load.stream);
    std::printf("cached %s %s: preparing it again\n", cache.c_str(),
                load.ok() ? "has other flip parameters" : load.error.c_str());
  }
  const Mesh big = meshcast::bench::loop_subdivided(meshcast::bench::load_mesh(data + "/armadillo.off"), 3);
  std::printf("prepared armadillo.off x Loop^3: %zu vertices, %zu faces ... ", big.n_vertices(), big.n_faces());
  std::fflush(stdout);
  meshcast::server::DecomposeOptions options;
  options.model_name = "armadillo-loop3";
  const auto start = std::chrono::steady_clock::now();
  auto stream = meshcast::server::decompose(big, options).stream;
  std::printf("%.1f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  fs::create_directories(cache.parent_path());
  const auto bytes = meshcast::proto::encode_stream_file(stream);
  std::ofstream(cache, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return stream;
}

struct Result {
  std::string name;
  int exit_code = -1;
  nlohmann::json status;
  std::uint64_t proc_drops = 0;
};

// What meshcast-client@.service and docker-compose.yml set: the engine's arrays (about 450 MB
// here) in 2 MB pages, so that its scattered reads miss the TLB less and a first touch faults once
// per 2 MB, not per 4 kB.
constexpr const char* kHugePages = "glibc.malloc.hugetlb=1";

// `tunables`: the client's GLIBC_TUNABLES (nullptr: this process's environment as it is).
Result run_client(const std::string& bin, const fs::path& work, const std::string& name,
                  const std::vector<std::string>& extra, double timeout_s, const char* tunables = nullptr) {
  Result r;
  r.name = name;
  const fs::path out = work / name;
  fs::remove_all(out);
  const fs::path status = work / (name + ".json");
  // clang-format off
  std::vector<std::string> argv = {bin + "/meshcast-client",
                                   "--group", std::string(kGroup) + ":" + std::to_string(kPort),
                                   "--interface", "127.0.0.1", "--out", out.string(), "--status", status.string(),
                                   "--exit-when", "complete", "--timeout", std::to_string(timeout_s) + "s",
                                   "--rcvbuf", "64M", "--log-level", "warn"};
  // clang-format on
  argv.insert(argv.end(), extra.begin(), extra.end());
  const std::uint64_t before = proc_udp_drops();
  // The child gets this process's environment as it is when it starts: set it for that moment.
  const char* inherited = std::getenv("GLIBC_TUNABLES");
  const bool had = inherited != nullptr;
  const std::string saved = had ? inherited : "";
  if (tunables) setenv("GLIBC_TUNABLES", tunables, 1);
  ChildProcess client(argv, (work / (name + ".log")).string());
  if (tunables) had ? setenv("GLIBC_TUNABLES", saved.c_str(), 1) : unsetenv("GLIBC_TUNABLES");
  // /proc/net/udp while it runs: the kernel's own count for the socket, beside SO_RXQ_OVFL.
  std::uint64_t peak = before;
  for (;;) {
    const auto code = client.wait(20ms);
    peak = std::max(peak, proc_udp_drops());
    if (code) {
      r.exit_code = *code;
      break;
    }
  }
  r.proc_drops = peak - before;
  std::ifstream in(status);
  r.status = nlohmann::json::parse(in, nullptr, false);
  return r;
}

double number(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : -1.0;
}

int benchmark(double timeout_s) {
  spdlog::set_level(spdlog::level::warn);
  const std::string bin = MESHCAST_BIN_DIR;
  const std::string data = MESHCAST_TEST_DATA;
  const fs::path work = fs::path(MESHCAST_BUILD_DIR) / "bench-client";
  fs::create_directories(work);

  const auto stream = large_stream(data, work / "armadillo-loop3.mcs");
  const auto packets = meshcast::proto::packetize(stream, meshcast::proto::kDefaultPacketSize);
  const meshcast::server::Carousel carousel(packets, 1, kRate);
  const double cycle = static_cast<double>(carousel.announce().cycle_us) * 1e-6;
  std::printf(
      "model: %zu base + %zu stream vertices; %zu datagrams per cycle, %.1f MB; cycle time at 100 Mbit/s: %.3f s\n",
      stream.base.positions.size(), stream.vertices.size(), carousel.cycle().size(),
      static_cast<double>(carousel.wire_bytes_per_cycle()) / 1e6, cycle);

  ChildProcess server({bin + "/meshcast-server", "--model", (work / "armadillo-loop3.mcs").string(), "--group",
                      std::string(kGroup) + ":" + std::to_string(kPort), "--interface", "127.0.0.1", "--rate",
                      "100M", "--j", "1", "--log-level", "warn"},
                     (work / "server.log").string());
  std::this_thread::sleep_for(3s);  // the server loads the .mcs and starts sending

  std::vector<Result> results;
  // Baseline: everything but the engine (every vertex falls outside the region).
  results.push_back(run_client(bin, work, "baseline", {"--roi", "sphere:1e30,1e30,1e30,1"}, timeout_s));
  results.push_back(run_client(bin, work, "client", {}, timeout_s));
  results.push_back(run_client(bin, work, "hugepages", {}, timeout_s, kHugePages));
  // The same client inserting what came before the base mesh in turn (--early in-turn).
  results.push_back(run_client(bin, work, "in-turn", {"--early", "in-turn"}, timeout_s));
  server.stop();

  std::printf(
      "goal: time to complete (first packet to complete) <= 1.10 x cycle = %.3f s, 0 queue drops, 0 kernel drops\n",
      1.1 * cycle);
  std::printf("%-9s %5s %9s %9s %9s %8s %8s %8s %8s %9s %12s %s\n", "run", "exit", "to base", "complete", "x cycle",
              "queue", "rxq_ovfl", "proc", "lost", "inserted", "insert v/s", "goal");
  int failures = 0;
  for (const auto& r : results) {
    const auto& s = r.status;
    const double first = number(s, "seconds_to_first_packet");
    const double base = number(s, "seconds_to_base");
    const double complete = number(s, "seconds_to_complete");
    const double to_complete = complete >= 0 && first >= 0 ? complete - first : -1;
    const double inserted = number(s, "vertices_inserted");
    const double rate = complete > base && base >= 0 ? number(s, "vertices_received") / (complete - base) : 0;
    const bool ok = r.exit_code == 0 && to_complete >= 0 && to_complete <= 1.1 * cycle &&
                    number(s, "queue_drops") == 0 && number(s, "kernel_drops") == 0 && r.proc_drops == 0;
    if (!ok && (r.name == "client" || r.name == "hugepages")) ++failures;
    std::printf("%-9s %5d %9.3f %9.3f %9.2f %8.0f %8.0f %8llu %8.0f %9.0f %12.0f %s\n", r.name.c_str(), r.exit_code,
                base - first, to_complete, to_complete / cycle, number(s, "queue_drops"), number(s, "kernel_drops"),
                static_cast<unsigned long long>(r.proc_drops), number(s, "packets_lost_estimate"), inserted, rate,
                ok ? "ok" : "MISSED");
  }
  std::printf("(insert v/s: stream vertices received / (complete - base), the rate the rebuild thread sustained)\n");
  return failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_client: meshcast-client beside meshcast-server at 100 Mbit/s on loopback, armadillo x Loop^3 "
               "(1.66M vertices; prepared once, then cached): time to complete against the cycle time, queue and "
               "kernel drops, beside the client without the engine, with --early in-turn, and with glibc's malloc on "
               "transparent huge pages (as its systemd unit runs it). Exit 1 when the client misses its goal",
               "bench_client"};
  double timeout_s = 120;
  app.add_option("TIMEOUT", timeout_s, "seconds each client may take (default 120)")
      ->check(meshcast::common::finite_range(1, 1e6))
      ->type_name("");
  return meshcast::bench::run_bench(app, argc, argv, [&] { return benchmark(timeout_s); });
}
