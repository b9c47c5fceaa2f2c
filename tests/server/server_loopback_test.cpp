// Guards meshcast-server end to end on loopback multicast: the datagrams of two cycles
// equal the pure schedule (order, sizes, CRCs, session id), the rate holds, two channels
// from a config file both arrive, SIGHUP reloads (a new signing key too), --drop drops,
// --cycles stops after that many cycles, and bad input exits 2.
#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../child_process.hpp"
#include "common/multicast.hpp"
#include "common/signing.hpp"
#include "proto/datagram.hpp"
#include "proto/stream_file.hpp"
#include "server/carousel.hpp"
#include "tests/server/synthetic_stream.hpp"

extern char** environ;

namespace {

using namespace meshcast;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

// Groups and ports unique to this process, so parallel test processes do not meet.
std::string group(int n) { return "239.255." + std::to_string(getpid() % 250) + "." + std::to_string(n); }
unsigned short port(int n) { return static_cast<unsigned short>(20000 + (getpid() * 7 + n) % 40000); }

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("meshcast-server-test-" + std::to_string(getpid()) + "-" +
                                         std::to_string(Clock::now().time_since_epoch().count()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

void write_file(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The real daemon from MESHCAST_BIN_DIR, its stderr in a file.
class Daemon {
 public:
  Daemon(std::vector<std::string> args, fs::path log, const std::vector<std::string>& extra_env = {})
      : log_(std::move(log)) {
    args.insert(args.begin(), std::string(MESHCAST_BIN_DIR) + "/meshcast-server");
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    std::vector<std::string> env_strings(extra_env);
    for (char** e = environ; *e != nullptr; ++e) env_strings.emplace_back(*e);
    std::vector<char*> env;
    for (auto& e : env_strings) env.push_back(e.data());
    env.push_back(nullptr);
    const int rc = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), env.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) pid_ = -1;
  }
  ~Daemon() {
    if (pid_ > 0 && !exit_code_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  void signal(int sig) { kill(pid_, sig); }
  // Whether the process has a handler for `sig` (SigCgt in /proc/PID/status).
  bool catches(int sig) const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(status, line);)
      if (line.rfind("SigCgt:", 0) == 0) return (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1;
    return false;
  }
  // The exit code, or nullopt if it has not exited within `timeout`.
  std::optional<int> wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (!exit_code_) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (Clock::now() > deadline) return std::nullopt;
      std::this_thread::sleep_for(10ms);
    }
    return exit_code_;
  }
  std::string log() const { return read_text(log_); }

 private:
  pid_t pid_ = -1;
  fs::path log_;
  std::optional<int> exit_code_;
};

struct Datagram {
  std::vector<std::uint8_t> bytes;
  // When the kernel received it (SO_TIMESTAMPNS), so a test process that is scheduled late
  // under load does not distort the measured rate.
  std::chrono::nanoseconds at{};
};

class Receiver {
 public:
  explicit Receiver(const std::string& group_text, const std::string& interface = "127.0.0.1") {
    std::string error;
    auto g = common::parse_group(group_text, &error);
    if (!g) throw std::runtime_error(error);
    socket_.emplace(common::open_receiver(io_, *g, {interface, 8 << 20, ""}));
    const int on = 1;
    setsockopt(socket_->native_handle(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  }
  std::optional<Datagram> receive(std::chrono::milliseconds timeout) {
    pollfd p{socket_->native_handle(), POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
    Datagram d;
    d.bytes.resize(65536);
    iovec iov{d.bytes.data(), d.bytes.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr message{};
    message.msg_iov = &iov;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const auto n = recvmsg(socket_->native_handle(), &message, 0);
    if (n < 0) return std::nullopt;
    timespec when{};
    clock_gettime(CLOCK_REALTIME, &when);  // if the kernel gave no timestamp
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) std::memcpy(&when, CMSG_DATA(c), sizeof when);
    }
    d.at = std::chrono::seconds(when.tv_sec) + std::chrono::nanoseconds(when.tv_nsec);
    d.bytes.resize(static_cast<std::size_t>(n));
    return d;
  }
  // Datagrams from the next sequence-0 datagram of `session` (any session if 0) on, `count` of them.
  std::vector<Datagram> capture_from_cycle_start(std::size_t count, std::uint64_t session,
                                                 std::chrono::seconds timeout = 20s) {
    std::vector<Datagram> out;
    const auto deadline = Clock::now() + timeout;
    while (out.size() < count && Clock::now() < deadline) {
      auto d = receive(1000ms);
      if (!d) continue;
      auto f = proto::unframe(d->bytes);
      if (out.empty()) {
        if (!f || f->header.sequence != 0) continue;
        if (session != 0 && f->header.session_id != session) continue;
      }
      out.push_back(std::move(*d));
    }
    return out;
  }

 private:
  asio::io_context io_;
  std::optional<asio::ip::udp::socket> socket_;
};

proto::Stream make_model(const TempDir& dir, const std::string& file, std::uint32_t seed, std::size_t n = 3000) {
  auto stream = server::testing::synthetic_stream(n, 100, seed, "model" + std::to_string(seed));
  write_file(dir / file, proto::encode_stream_file(stream));
  return stream;
}

// The first difference between what arrived and the schedule, or "" if none.
std::string schedule_mismatch(const std::vector<Datagram>& got, const server::Carousel& expected) {
  const auto& cycle = expected.cycle();
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (got[i].bytes != cycle[i % cycle.size()]) return "datagram " + std::to_string(i) + " differs from the schedule";
  }
  return {};
}

// Every datagram equals the schedule's, position by position, from a cycle start on.
void expect_schedule(const std::vector<Datagram>& got, const server::Carousel& expected) {
  const auto& cycle = expected.cycle();
  for (std::size_t i = 0; i < got.size(); ++i) {
    const auto& want = cycle[i % cycle.size()];
    auto f = proto::unframe(got[i].bytes);
    ASSERT_TRUE(f.ok()) << "datagram " << i << ": " << proto::to_string(f.error());
    EXPECT_EQ(f->header.session_id, expected.session_id()) << i;
    EXPECT_EQ(f->header.sequence, i % cycle.size()) << i;
    EXPECT_LE(got[i].bytes.size(), 1200u);
    ASSERT_EQ(got[i].bytes.size(), want.size()) << "datagram " << i;
    ASSERT_TRUE(got[i].bytes == want) << "datagram " << i << " differs from the schedule";
  }
}

}  // namespace

TEST(ServerLoopbackTest, TwoCyclesMatchTheScheduleAtTheRate) {
  TempDir dir;
  const auto stream = make_model(dir, "model.mcs", 1);
  const std::uint64_t rate = 4'000'000;
  const server::Carousel expected(proto::packetize(stream, 1200), 3, rate);
  const auto g = group(1) + ":" + std::to_string(port(1));
  Receiver receiver(g);
  Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "4M",
                 "--j", "3", "--log-level", "debug"},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());

  const auto per_cycle = expected.cycle().size();
  auto got = receiver.capture_from_cycle_start(2 * per_cycle, expected.session_id());
  ASSERT_EQ(got.size(), 2 * per_cycle) << daemon.log();
  expect_schedule(got, expected);

  // The rate over about a second more (the start-up burst is long gone), headers counted.
  std::uint64_t wire = 0;
  const auto first = receiver.receive(2000ms);
  ASSERT_TRUE(first);
  auto last = first->at;
  while (last - first->at < 1500ms) {
    auto d = receiver.receive(2000ms);
    ASSERT_TRUE(d) << "the stream stopped";
    wire += d->bytes.size() + server::kIpv4UdpOverhead;
    last = d->at;
  }
  const double measured = static_cast<double>(wire) * 8 / std::chrono::duration<double>(last - first->at).count();
  EXPECT_NEAR(measured / rate, 1.0, 0.05) << "measured " << measured << " bit/s";

  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
  const auto log = daemon.log();
  for (const char* needle : {"n = 3004", "m = 100", "k = 30", "j = 3", "packets per cycle", "base fragments",
                             "cycle time", "segment time", "tune-in wait", "redundancy (j-1)/k = 6.67%",
                             "extra bytes per cycle"}) {
    EXPECT_NE(log.find(needle), std::string::npos) << needle << " missing from the start-up log:\n" << log;
  }
}

TEST(ServerLoopbackTest, ConfigWithTwoChannelsOnTwoGroups) {
  TempDir dir;
  const auto a = make_model(dir, "a.mcs", 2, 2000);
  const auto b = make_model(dir, "b.mcs", 3, 1500);
  const server::Carousel expected_a(proto::packetize(a, 1200), 2, 3'000'000);
  const server::Carousel expected_b(proto::packetize(b, 800), 1, 2'000'000);
  ASSERT_NE(expected_a.session_id(), expected_b.session_id());
  // Two groups on one port: each receiver must see only its own group.
  const auto ga = group(2) + ":" + std::to_string(port(2));
  const auto gb = group(3) + ":" + std::to_string(port(2));
  write_text(dir / "server.conf", "# two channels\ninterface = 127.0.0.1\nlog-level = \"debug\"\n\n"
                                  "[alpha]\nmodel = \"" + (dir / "a.mcs").string() + "\"\ngroup = \"" + ga +
                                      "\"\nrate = \"3M\"\nj = 2\n\n"
                                      "[beta]\nmodel = \"" + (dir / "b.mcs").string() + "\"\ngroup = \"" + gb +
                                      "\"\nrate = 2M\npacket_size = 800\n");
  Receiver ra(ga);
  Receiver rb(gb);
  Daemon daemon({"--config", (dir / "server.conf").string()}, dir / "server.log");
  ASSERT_TRUE(daemon.started());
  auto got_a = ra.capture_from_cycle_start(expected_a.cycle().size(), 0);
  auto got_b = rb.capture_from_cycle_start(expected_b.cycle().size(), 0);
  ASSERT_EQ(got_a.size(), expected_a.cycle().size()) << daemon.log();
  ASSERT_EQ(got_b.size(), expected_b.cycle().size()) << daemon.log();
  expect_schedule(got_a, expected_a);
  expect_schedule(got_b, expected_b);
  daemon.signal(SIGINT);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

// A section renamed, all else the same: its metrics are labelled with the new name (they kept
// the old one, as the channel was kept as it was), and its session goes on.
TEST(ServerLoopbackTest, SighupWithARenamedChannelLabelsItsMetricsAnew) {
  TempDir dir;
  const auto stream = make_model(dir, "m.mcs", 4, 1000);
  const server::Carousel expected(proto::packetize(stream, 1200), 1, 2'000'000);
  const auto g = group(15) + ":" + std::to_string(port(15));
  const auto metrics = dir / "server.prom";
  auto config = [&](const std::string& section) {
    write_text(dir / "server.conf", "metrics = \"" + metrics.string() + "\"\n[" + section + "]\nmodel = \"" +
                                        (dir / "m.mcs").string() + "\"\ngroup = \"" + g +
                                        "\"\ninterface = 127.0.0.1\nrate = 2M\n");
  };
  auto metrics_hold = [&](const std::string& text) {
    const auto deadline = Clock::now() + 20s;
    while (Clock::now() < deadline) {
      std::ifstream in(metrics);
      const std::string now{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
      if (now.find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  };
  config("x");
  Daemon daemon({"--config", (dir / "server.conf").string()}, dir / "server.log");
  ASSERT_TRUE(daemon.started());
  ASSERT_TRUE(metrics_hold("datagrams_total{channel=\"x\"}")) << daemon.log();
  config("y");
  daemon.signal(SIGHUP);
  ASSERT_TRUE(metrics_hold("datagrams_total{channel=\"y\"}")) << daemon.log();
  std::ifstream in(metrics);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_EQ(text.find("channel=\"x\""), std::string::npos) << text;
  EXPECT_NE(text.find("session=\"" + proto::session_hex(expected.session_id()) + "\""), std::string::npos) << text;
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

TEST(ServerLoopbackTest, SighupReloadsAndAChangedModelGetsANewSession) {
  TempDir dir;
  const auto first = make_model(dir, "m.mcs", 4, 1000);
  const server::Carousel expected_first(proto::packetize(first, 1200), 1, 2'000'000);
  const auto g = group(4) + ":" + std::to_string(port(4));
  write_text(dir / "server.conf", "[only]\nmodel = \"" + (dir / "m.mcs").string() + "\"\ngroup = \"" + g +
                                      "\"\ninterface = 127.0.0.1\nrate = 2M\n");
  Receiver receiver(g);
  Daemon daemon({"--config", (dir / "server.conf").string()}, dir / "server.log");
  ASSERT_TRUE(daemon.started());
  auto got = receiver.capture_from_cycle_start(expected_first.cycle().size(), 0);
  ASSERT_EQ(got.size(), expected_first.cycle().size()) << daemon.log();
  expect_schedule(got, expected_first);

  // The same model again: the session goes on.
  daemon.signal(SIGHUP);
  const auto unchanged_deadline = Clock::now() + 20s;
  while (daemon.log().find("unchanged") == std::string::npos && Clock::now() < unchanged_deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(daemon.log().find("unchanged"), std::string::npos) << daemon.log();

  const auto second = make_model(dir, "m.mcs", 5, 1000);
  const server::Carousel expected_second(proto::packetize(second, 1200), 1, 2'000'000);
  ASSERT_NE(expected_second.session_id(), expected_first.session_id());
  daemon.signal(SIGHUP);
  got = receiver.capture_from_cycle_start(expected_second.cycle().size(), expected_second.session_id());
  ASSERT_EQ(got.size(), expected_second.cycle().size()) << daemon.log();
  expect_schedule(got, expected_second);

  // A broken config on reload: the old channel goes on.
  write_text(dir / "server.conf", "[only]\nmodel = \"/nonexistent.mcs\"\ngroup = \"" + g + "\"\n");
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(300ms);
  got = receiver.capture_from_cycle_start(expected_second.cycle().size(), expected_second.session_id());
  ASSERT_EQ(got.size(), expected_second.cycle().size()) << daemon.log();
  EXPECT_NE(daemon.log().find("reload failed"), std::string::npos) << daemon.log();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

// A new key under the same path is a change: the reload must not keep signing with the old one.
TEST(ServerLoopbackTest, SighupWithANewSigningKeySignsWithIt) {
  TempDir dir;
  make_model(dir, "m.mcs", 6, 1000);
  const auto old_key = common::SigningKey::generate(), new_key = common::SigningKey::generate();
  const auto secret = (dir / "key").string(), pub = (dir / "key.pub").string();
  common::save_key_pair(old_key, secret, pub, false);
  const auto g = group(6) + ":" + std::to_string(port(6));
  write_text(dir / "server.conf", "[only]\nmodel = \"" + (dir / "m.mcs").string() + "\"\ngroup = \"" + g +
                                      "\"\ninterface = 127.0.0.1\nrate = 2M\nsign-key = \"" + secret + "\"\n");
  Receiver receiver(g);
  Daemon daemon({"--config", (dir / "server.conf").string()}, dir / "server.log");
  ASSERT_TRUE(daemon.started());
  auto next_signed_by = [&](const common::SigningKey& key, std::chrono::milliseconds wait = 2000ms) {
    const auto d = receiver.receive(wait);
    if (!d || d->bytes.size() <= proto::kSignatureSize) return false;
    const std::span<const std::uint8_t> bytes(d->bytes);
    const std::size_t covered = bytes.size() - proto::kSignatureSize;
    return common::Verifier(key.public_key()).verify(bytes.first(covered), bytes.subspan(covered));
  };
  ASSERT_TRUE(next_signed_by(old_key, 20000ms)) << daemon.log();
  // The channel's first line (also --check's) says it signs.
  const std::regex signed_line(R"(\[only\] \S+ \(.*\) -> .* session [0-9a-f]{16}, signed\n)");
  EXPECT_TRUE(std::regex_search(daemon.log(), signed_line)) << daemon.log();

  common::save_key_pair(new_key, secret, pub, true);
  daemon.signal(SIGHUP);
  const auto deadline = Clock::now() + 20s;
  while (daemon.log().find("reloaded") == std::string::npos && Clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_NE(daemon.log().find("reloaded"), std::string::npos) << daemon.log();
  // Datagrams sent before the swap may still be queued (about 400 a second go by at 2 Mbit/s).
  bool switched = false;
  for (int i = 0; i < 2000 && !switched; ++i) switched = next_signed_by(new_key);
  ASSERT_TRUE(switched) << daemon.log();
  for (int i = 0; i < 50; ++i) EXPECT_TRUE(next_signed_by(new_key)) << i;
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

TEST(ServerLoopbackTest, DropLosesASeededFraction) {
  TempDir dir;
  const auto stream = make_model(dir, "model.mcs", 6, 6000);
  const server::Carousel expected(proto::packetize(stream, 1200), 1, 8'000'000);
  const auto g = group(5) + ":" + std::to_string(port(5));
  Receiver receiver(g);
  Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "8M",
                 "--drop", "0.3", "--seed", "9"},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());
  // Count what arrives against the sequence numbers that went by, over about 600 datagrams.
  std::size_t received = 0;
  std::uint64_t positions = 0;
  std::optional<std::uint32_t> previous;
  const auto per_cycle = expected.cycle().size();
  const auto deadline = Clock::now() + 30s;
  while (positions < 600 && Clock::now() < deadline) {
    auto d = receiver.receive(1000ms);
    if (!d) continue;
    auto f = proto::unframe(d->bytes);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->header.session_id, expected.session_id());
    if (previous) {
      positions += (f->header.sequence + per_cycle - *previous) % per_cycle;
      ++received;
    }
    previous = f->header.sequence;
  }
  ASSERT_GE(positions, 600u) << daemon.log();
  const double kept = static_cast<double>(received) / static_cast<double>(positions);
  EXPECT_NEAR(kept, 0.7, 0.07);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

// --check is one line, which names what sets the broadcast's pace: j and the cycle time.
// Options it ignores, and a secret key others can read, are warnings on stderr beside it.
TEST(ServerLoopbackTest, CheckLineNamesJAndTheCycleTimeAndIgnoredOptions) {
  TempDir dir;
  const auto stream = make_model(dir, "model.mcs", 10);
  const server::Carousel expected(proto::packetize(stream, 1200), 4, 8'000'000);
  char cycle[32];
  std::snprintf(cycle, sizeof cycle, "%.3f s", static_cast<double>(expected.announce().cycle_us) / 1e6);
  // Its report goes to stdout, which Daemon discards.
  const auto log = dir / "check.log";
  meshcast::testing::ChildProcess check({std::string(MESHCAST_BIN_DIR) + "/meshcast-server", "--model",
                                         (dir / "model.mcs").string(), "--group", "239.255.1.1:5000", "--interface",
                                         "127.0.0.1", "--rate", "8M", "--j", "4", "--check"},
                                        log.string());
  ASSERT_EQ(check.wait(20s), 0) << read_text(log);
  const auto out = read_text(log);
  EXPECT_EQ(out.rfind("meshcast-server: check passed, would send 1 channel: [main] ", 0), 0u) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
  const std::string tail = ", unsigned, j = 4, cycle " + std::string(cycle) + "\n";
  EXPECT_EQ(out.substr(out.size() - std::min(out.size(), tail.size())), tail) << out;
  // A stream file ignores the options for mesh input: given, they are a warning, not silence.
  meshcast::testing::ChildProcess ignored({std::string(MESHCAST_BIN_DIR) + "/meshcast-server", "--model",
                                           (dir / "model.mcs").string(), "--group", "239.255.1.1:5000", "--interface",
                                           "127.0.0.1", "--quant-bits", "10", "--base-faces", "300", "--check"},
                                          log.string());
  ASSERT_EQ(ignored.wait(20s), 0) << read_text(log);
  EXPECT_NE(read_text(log).find("warning: [main] --quant-bits, --base-faces: no effect, since " +
                                (dir / "model.mcs").string() + " is a stream file"),
            std::string::npos)
      << read_text(log);
  // A warning while the config loads goes to stderr as log lines do, not to the report's stdout.
  const auto secret = (dir / "open.key").string();
  common::save_key_pair(common::SigningKey::generate(), secret, secret + ".pub", false);
  ::chmod(secret.c_str(), 0644);
  Daemon open_key({"--model", (dir / "model.mcs").string(), "--group", "239.255.1.1:5000", "--interface",
                   "127.0.0.1", "--sign-key", secret, "--check"},
                  dir / "stderr.log");
  ASSERT_TRUE(open_key.started());
  ASSERT_EQ(open_key.wait(20s), 0) << open_key.log();
  EXPECT_NE(open_key.log().find("meshcast-server warning: secret key file " + secret + " can be read by others"),
            std::string::npos)
      << open_key.log();
}

// --cycles 2: exactly two cycles from sequence 0 on, in the schedule's order, then the
// daemon stops by itself with exit 0 (the demo network's one-cycle phase relies on it).
TEST(ServerLoopbackTest, CyclesSendsThatManyThenExits) {
  TempDir dir;
  // In a deep folder: the start-up lines stay whole however long the model's path is.
  const std::string folder = std::string(200, 'a') + "/" + std::string(200, 'b') + "/" + std::string(200, 'c');
  std::filesystem::create_directories(dir / folder);
  const auto stream = make_model(dir, folder + "/model.mcs", 10);
  const server::Carousel expected(proto::packetize(stream, 1200), 4, 8'000'000);
  const auto g = group(10) + ":" + std::to_string(port(10));
  Receiver receiver(g);
  const auto metrics = dir / "server.prom";
  Daemon daemon({"--model", (dir / folder / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "8M",
                 "--j", "4", "--cycles", "2", "--metrics", metrics.string()},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());
  ASSERT_EQ(daemon.wait(20s), 0) << daemon.log();
  std::vector<Datagram> got;
  while (auto d = receiver.receive(200ms)) got.push_back(std::move(*d));
  const auto per_cycle = expected.cycle().size();
  ASSERT_EQ(got.size(), 2 * per_cycle) << daemon.log();
  expect_schedule(got, expected);
  const auto log = daemon.log();
  EXPECT_NE(log.find("/model.mcs, stream file) -> " + g + " at 8 Mbit/s, session " +
                     proto::session_hex(expected.session_id()) + ", unsigned\n"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("stops after 2 cycles"), std::string::npos) << log;
  EXPECT_NE(log.find("sent 2 cycles: stopping"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped after " + std::to_string(2 * per_cycle) + " datagrams"), std::string::npos) << log;
  // --metrics: the final counts, written on the way out.
  std::ifstream in(metrics);
  const std::string prom((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(prom.find("meshcast_server_datagrams_total{channel=\"main\"} " + std::to_string(2 * per_cycle) + "\n"),
            std::string::npos)
      << prom;
  EXPECT_NE(prom.find("meshcast_server_cycles_total{channel=\"main\"} 2\n"), std::string::npos) << prom;
}

// A one-triangle model at 1 Gbit/s: the whole run goes out in the first burst, before the
// daemon has armed its signals and timers, and it still stops (it used to hang).
TEST(ServerLoopbackTest, CyclesStopsWhenTheFirstBurstHoldsThemAll) {
  TempDir dir;
  const auto g = group(11) + ":" + std::to_string(port(11));
  Daemon daemon({"--model", std::string(MESHCAST_TEST_DATA) + "/triangle.off", "--group", g, "--interface",
                 "127.0.0.1", "--rate", "1G", "--cycles", "1"},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("sent 1 cycle: stopping"), std::string::npos) << daemon.log();
}

// A mesh is prepared as meshcast-prep prepares it: its decomposition checked by a simulated
// lossless rebuild (bull's needs more than one), unless --rebuild-tolerance 0.
TEST(ServerLoopbackTest, AMeshsDecompositionIsChecked) {
  TempDir dir;
  const auto model = std::string(MESHCAST_TEST_DATA) + "/bull.off";
  const auto g = group(14) + ":" + std::to_string(port(14));
  Daemon checked({"--model", model, "--group", g, "--interface", "127.0.0.1", "--rate", "100M", "--cycles", "1"},
                 dir / "checked.log");
  ASSERT_TRUE(checked.started());
  EXPECT_EQ(checked.wait(300s), 0) << checked.log();  // nine decompositions, each checked twice
  EXPECT_NE(checked.log().find("lossless rebuild of decomposition 2"), std::string::npos) << checked.log();
  EXPECT_NE(checked.log().find("decompositions checked: lossless Hausdorff"), std::string::npos) << checked.log();
  Daemon unchecked({"--model", model, "--group", g, "--interface", "127.0.0.1", "--rate", "100M", "--cycles", "1",
                    "--rebuild-tolerance", "0"},
                   dir / "unchecked.log");
  ASSERT_TRUE(unchecked.started());
  EXPECT_EQ(unchecked.wait(120s), 0) << unchecked.log();
  EXPECT_EQ(unchecked.log().find("lossless"), std::string::npos) << unchecked.log();
}

TEST(ServerLoopbackTest, BadInputIsOneLineAndExitTwo) {
  TempDir dir;
  make_model(dir, "ok.mcs", 7, 100);
  write_file(dir / "bad.mcs", {1, 2, 3, 4, 5});
  write_text(dir / "bad.conf",
             "[a]\nmodel = \"" + (dir / "ok.mcs").string() + "\"\ngroup = \"239.255.1.1:5000\"\nrat = 5M\n");
  const std::string ok = (dir / "ok.mcs").string();
  const std::map<std::string, std::vector<std::string>> cases{
      {"not multicast", {"--model", ok, "--group", "10.1.2.3:5000"}},
      {"no port", {"--model", ok, "--group", "239.255.1.1"}},
      {"unreadable model", {"--model", (dir / "missing.mcs").string(), "--group", "239.255.1.1:5000"}},
      {"corrupt model", {"--model", (dir / "bad.mcs").string(), "--group", "239.255.1.1:5000"}},
      {"rate 0", {"--model", ok, "--group", "239.255.1.1:5000", "--rate", "0"}},
      {"bad rate", {"--model", ok, "--group", "239.255.1.1:5000", "--rate", "fast"}},
      {"small packets", {"--model", ok, "--group", "239.255.1.1:5000", "--packet-size", "511"}},
      {"unknown option", {"--model", ok, "--group", "239.255.1.1:5000", "--colour", "red"}},
      {"j and latency", {"--model", ok, "--group", "239.255.1.1:5000", "--j", "2", "--latency", "1s"}},
      {"bad interface", {"--model", ok, "--group", "239.255.1.1:5000", "--interface", "no-such-if0"}},
      {"unknown config key", {"--config", (dir / "bad.conf").string()}},
      {"missing config", {"--config", (dir / "none.conf").string()}},
  };
  for (const auto& [what, args] : cases) {
    Daemon daemon(args, dir / "err.log");
    ASSERT_TRUE(daemon.started());
    EXPECT_EQ(daemon.wait(20s), 2) << what << ": " << daemon.log();
    const auto err = daemon.log();
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << what << ": " << err;
    EXPECT_EQ(err.rfind("meshcast-server: ", 0), 0u) << what << ": " << err;
  }
}

// IPv6 multicast does not route over lo: the test runs in a network namespace of its own
// with a veth pair, using the sender's multicast loopback (root only; skipped otherwise).
TEST(ServerLoopbackTest, Ipv6GroupInANetworkNamespace) {
  TempDir dir;
  const auto stream = make_model(dir, "model.mcs", 8, 2000);
  const server::Carousel expected(proto::packetize(stream, 1200), 2, 2'000'000, server::kIpv6UdpOverhead);
  int report[2];
  // Close-on-exec: the daemon must not hold the pipe open, or the read below never ends.
  ASSERT_EQ(pipe2(report, O_CLOEXEC), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(report[0]);
    std::string message;
    int code = 0;
    if (unshare(CLONE_NEWNET) != 0 ||
        std::system("ip link set lo up && ip link add mc0 type veth peer name mc1 && ip link set mc0 up && "
                    "ip link set mc1 up && ip -6 addr add fd00::1/64 dev mc0 nodad") != 0) {
      code = 77;
    } else {
      try {
        const std::string g = "[ff15::4d43]:" + std::to_string(port(6));
        Receiver receiver(g, "mc0");
        Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "mc0", "--rate", "2M",
                       "--j", "2"},
                      dir / "server6.log");
        auto got = receiver.capture_from_cycle_start(2 * expected.cycle().size(), expected.session_id());
        if (got.size() != 2 * expected.cycle().size()) {
          message = "received " + std::to_string(got.size()) + " datagrams:\n" + daemon.log();
        } else {
          message = schedule_mismatch(got, expected);
        }
        daemon.signal(SIGTERM);
        if (message.empty() && daemon.wait(10s) != 0) message = "no clean exit: " + daemon.log();
      } catch (const std::exception& e) {
        message = e.what();
      }
      code = message.empty() ? 0 : 1;
    }
    if (write(report[1], message.data(), message.size()) < 0) code = 3;
    _exit(code);
  }
  close(report[1]);
  std::string message;
  char buffer[4096];
  for (ssize_t n; (n = read(report[0], buffer, sizeof buffer)) > 0;)
    message.append(buffer, static_cast<std::size_t>(n));
  close(report[0]);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  if (WEXITSTATUS(status) == 77) GTEST_SKIP() << "no network namespace here (needs root and ip)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << message;
}

// A datagram socket at `path` standing in for the service manager; -1 if it cannot be bound.
int bind_notify_socket(const fs::path& path) {
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
  if (fd >= 0 && bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0) return fd;
  if (fd >= 0) close(fd);
  return -1;
}

// The next sd_notify message on `fd`, or nullopt if none comes within `timeout`.
std::optional<std::string> next_notify_message(int fd, std::chrono::milliseconds timeout) {
  pollfd p{fd, POLLIN, 0};
  if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
  char buffer[1024];
  const auto n = recv(fd, buffer, sizeof buffer, 0);
  if (n <= 0) return std::nullopt;
  return std::string(buffer, static_cast<std::size_t>(n));
}

// READY=1 once sending, STATUS= with the cycle count, WATCHDOG=1 when asked, STOPPING=1.
TEST(ServerLoopbackTest, NotifiesTheServiceManager) {
  TempDir dir;
  make_model(dir, "model.mcs", 9, 500);
  const auto socket_path = dir / "notify.sock";
  const int fd = bind_notify_socket(socket_path);
  ASSERT_GE(fd, 0);
  const auto g = group(7) + ":" + std::to_string(port(7));
  Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                dir / "server.log", {"NOTIFY_SOCKET=" + socket_path.string(), "WATCHDOG_USEC=200000"});
  ASSERT_TRUE(daemon.started());
  std::map<std::string, int> seen;
  std::string status;
  bool stopping_sent = false;
  const auto deadline = Clock::now() + 20s;
  while (Clock::now() < deadline) {
    if (!stopping_sent && seen["READY=1"] > 0 && seen["WATCHDOG=1"] >= 2 &&
        status.find("cycles") != std::string::npos) {
      daemon.signal(SIGTERM);
      stopping_sent = true;
    }
    if (seen["STOPPING=1"] > 0) break;
    const auto message = next_notify_message(fd, 500ms);
    if (!message) continue;
    if (message->rfind("STATUS=", 0) == 0) {
      status = *message;
      ++seen["STATUS"];
    } else {
      ++seen[*message];
    }
  }
  close(fd);
  EXPECT_GT(seen["READY=1"], 0) << daemon.log();
  EXPECT_GE(seen["WATCHDOG=1"], 2) << daemon.log();
  EXPECT_NE(status.find("cycles"), std::string::npos) << status;
  EXPECT_NE(status.find("bit/s"), std::string::npos) << status;
  EXPECT_GT(seen["STOPPING=1"], 0) << daemon.log();
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
}

// SIGTERM must stop the server whenever it lands. A timer wait that had completed when the
// signal handler cancelled it still ran, re-armed itself and kept the daemon up for good:
// with the watchdog ticking every 10 µs, 19 of 30 runs hung before the fix. The manager here
// never reads after READY=1, so the notifications also meet a full queue (they must not block).
TEST(ServerLoopbackTest, SigtermStopsItWhileTimersFire) {
  TempDir dir;
  make_model(dir, "model.mcs", 11, 500);
  const auto g = group(8) + ":" + std::to_string(port(8));
  std::mt19937 rng(3);
  for (int run = 0; run < 10; ++run) {
    const auto socket_path = dir / ("notify" + std::to_string(run) + ".sock");
    const int fd = bind_notify_socket(socket_path);
    ASSERT_GE(fd, 0);
    Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                  dir / "server.log", {"NOTIFY_SOCKET=" + socket_path.string(), "WATCHDOG_USEC=20"});
    ASSERT_TRUE(daemon.started());
    // The notifications of the start-up come first (the start timeout, the status).
    bool ready = false;
    while (!ready) {
      const auto message = next_notify_message(fd, 20s);
      if (!message) break;
      ready = *message == "READY=1";
    }
    if (ready) {
      std::this_thread::sleep_for(std::chrono::microseconds(rng() % 50000));
      daemon.signal(SIGTERM);
    }
    const auto code = ready ? daemon.wait(10s) : std::nullopt;
    close(fd);
    ASSERT_TRUE(ready) << daemon.log();
    ASSERT_EQ(code, 0) << "run " << run << ": still running 10 s after SIGTERM\n" << daemon.log();
  }
}

// An n × n grid over a gentle wave, as an OFF file: a mesh the server has to decimate.
void write_wave_off(const fs::path& path, int n) {
  std::ofstream out(path);
  out << "OFF\n" << n * n << " " << 2 * (n - 1) * (n - 1) << " 0\n";
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = double(i) / (n - 1), y = double(j) / (n - 1);
      out << x << " " << y << " " << 0.05 * std::sin(7 * x) * std::cos(5 * y) << "\n";
    }
  for (int i = 0; i + 1 < n; ++i)
    for (int j = 0; j + 1 < n; ++j) {
      const int a = i * n + j, b = a + 1, c = a + n, d = c + 1;
      out << "3 " << a << " " << c << " " << b << "\n3 " << b << " " << c << " " << d << "\n";
    }
}

// Before, SIGTERM at start-up waited for the whole preparation: seconds for this grid,
// a minute for a 1M-vertex mesh.
TEST(ServerLoopbackTest, SigtermWhilePreparingAtStartupStops) {
  TempDir dir;
  write_wave_off(dir / "model.off", 300);  // 90,000 vertices: seconds of decimation
  const auto g = group(9) + ":" + std::to_string(port(9));
  Daemon daemon({"--model", (dir / "model.off").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());
  // The daemon's signal set takes SIGTERM over just before the preparation starts.
  const auto deadline = Clock::now() + 30s;
  while (!daemon.catches(SIGTERM) && Clock::now() < deadline) std::this_thread::sleep_for(2ms);
  ASSERT_TRUE(daemon.catches(SIGTERM));
  daemon.signal(SIGHUP);  // ignored at start-up, with a warning
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(60s), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("stopped before sending"), std::string::npos) << daemon.log();
  EXPECT_EQ(daemon.log().find("sending on"), std::string::npos) << daemon.log();
}

// SIGTERM while a SIGHUP reload is still decimating a new mesh: the daemon stops without
// waiting for the decimation (seconds here, a minute for a 1M-vertex model) and says so.
TEST(ServerLoopbackTest, SigtermDuringAReloadAbandonsIt) {
  TempDir dir;
  write_wave_off(dir / "model.off", 20);
  const auto g = group(9) + ":" + std::to_string(port(9));
  Daemon daemon({"--model", (dir / "model.off").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                dir / "server.log");
  ASSERT_TRUE(daemon.started());
  auto wait_for_log = [&](const std::string& text) {
    const auto deadline = Clock::now() + 30s;
    while (daemon.log().find(text) == std::string::npos && Clock::now() < deadline) std::this_thread::sleep_for(5ms);
    return daemon.log().find(text) != std::string::npos;
  };
  ASSERT_TRUE(wait_for_log("sending on 1 channel")) << daemon.log();
  write_wave_off(dir / "model.off", 300);  // 90,000 vertices: seconds of decimation
  daemon.signal(SIGHUP);
  ASSERT_TRUE(wait_for_log("SIGHUP: reloading")) << daemon.log();
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(60s), 0) << daemon.log();
  EXPECT_NE(daemon.log().find("abandoned"), std::string::npos) << daemon.log();
  EXPECT_EQ(daemon.log().find("reloaded"), std::string::npos) << daemon.log();
}

// A mesh prepared at start-up pushes the manager's start timeout back before READY=1, so a
// long decimation (a minute for 1M vertices) is not killed as a start that hangs.
TEST(ServerLoopbackTest, ExtendsTheStartTimeoutWhilePreparing) {
  TempDir dir;
  write_wave_off(dir / "model.off", 60);
  const auto socket_path = dir / "notify.sock";
  const int fd = bind_notify_socket(socket_path);
  ASSERT_GE(fd, 0);
  const auto g = group(7) + ":" + std::to_string(port(7));
  Daemon daemon({"--model", (dir / "model.off").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                dir / "server.log", {"NOTIFY_SOCKET=" + socket_path.string()});
  ASSERT_TRUE(daemon.started());
  std::vector<std::string> messages;
  const auto deadline = Clock::now() + 60s;
  while (Clock::now() < deadline && std::find(messages.begin(), messages.end(), "READY=1") == messages.end()) {
    if (auto message = next_notify_message(fd, 500ms)) messages.push_back(std::move(*message));
  }
  close(fd);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
  const auto at = [&](const std::string& m) {
    return std::find(messages.begin(), messages.end(), m) - messages.begin();
  };
  ASSERT_LT(at("READY=1"), static_cast<long>(messages.size())) << daemon.log();
  EXPECT_LT(at("EXTEND_TIMEOUT_USEC=30000000"), at("READY=1"));
  EXPECT_LT(at("STATUS=preparing the models"), at("READY=1"));
}

// systemd arms its start timeout on RELOADING=1 too, and a reload prepares models as long
// as a start-up: the reload pushes it back the same way.
TEST(ServerLoopbackTest, ExtendsTheTimeoutWhileReloading) {
  TempDir dir;
  make_model(dir, "model.mcs", 12, 500);
  const auto socket_path = dir / "notify.sock";
  const int fd = bind_notify_socket(socket_path);
  ASSERT_GE(fd, 0);
  const auto g = group(12) + ":" + std::to_string(port(12));
  Daemon daemon({"--model", (dir / "model.mcs").string(), "--group", g, "--interface", "127.0.0.1", "--rate", "1M"},
                dir / "server.log", {"NOTIFY_SOCKET=" + socket_path.string()});
  ASSERT_TRUE(daemon.started());
  std::vector<std::string> messages;
  const auto count = [&](const std::string& m) { return std::count(messages.begin(), messages.end(), m); };
  bool reload_sent = false;
  const auto deadline = Clock::now() + 20s;
  while (Clock::now() < deadline && count("READY=1") < 2) {
    if (!reload_sent && count("READY=1") == 1) {
      daemon.signal(SIGHUP);
      reload_sent = true;
    }
    if (auto message = next_notify_message(fd, 500ms)) messages.push_back(std::move(*message));
  }
  close(fd);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
  ASSERT_EQ(count("READY=1"), 2) << daemon.log();
  const auto reloading = std::find(messages.begin(), messages.end(), "RELOADING=1");
  ASSERT_NE(reloading, messages.end()) << daemon.log();
  const auto ready_again = std::find(reloading, messages.end(), "READY=1");
  EXPECT_NE(std::find(reloading, ready_again, "EXTEND_TIMEOUT_USEC=30000000"), ready_again)
      << "no EXTEND_TIMEOUT_USEC between RELOADING=1 and READY=1";
}

// A reload that takes longer than the tick gets its timeout pushed back again, not only on
// RELOADING=1. The config file is a FIFO here: the reload waits in reading it until the test
// writes it, 14 s later: past the 10 s tick with room for a late timer, at no CPU cost.
TEST(ServerLoopbackTest, ExtendsTheTimeoutAgainWhileALongReloadRuns) {
  TempDir dir;
  make_model(dir, "model.mcs", 13, 500);
  const auto config = dir / "server.conf";
  ASSERT_EQ(mkfifo(config.c_str(), 0600), 0);
  const auto g = group(13) + ":" + std::to_string(port(13));
  const std::string text = "[only]\nmodel = \"" + (dir / "model.mcs").string() + "\"\ngroup = \"" + g +
                           "\"\ninterface = 127.0.0.1\nrate = 1M\n";
  // Hands the config to the next reader of the FIFO; false if none opens it within 20 s.
  const auto serve_config = [&] {
    const auto deadline = Clock::now() + 20s;
    int fd = -1;
    while ((fd = open(config.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC)) < 0 && Clock::now() < deadline)
      std::this_thread::sleep_for(20ms);  // ENXIO: nobody reads yet
    if (fd < 0) return false;
    const bool written = write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    close(fd);
    return written;
  };
  const auto socket_path = dir / "notify.sock";
  const int fd = bind_notify_socket(socket_path);
  ASSERT_GE(fd, 0);
  Daemon daemon({"--config", config.string()}, dir / "server.log", {"NOTIFY_SOCKET=" + socket_path.string()});
  ASSERT_TRUE(daemon.started());
  ASSERT_TRUE(serve_config()) << daemon.log();
  struct Message {
    std::string text;
    Clock::time_point at;
  };
  std::vector<Message> messages;
  const auto count = [&](const std::string& m) {
    return std::count_if(messages.begin(), messages.end(), [&](const Message& x) { return x.text == m; });
  };
  const auto collect_until = [&](Clock::time_point until, auto done) {
    while (Clock::now() < until && !done())
      if (auto m = next_notify_message(fd, 200ms)) messages.push_back({std::move(*m), Clock::now()});
  };
  collect_until(Clock::now() + 20s, [&] { return count("READY=1") == 1; });
  ASSERT_EQ(count("READY=1"), 1) << daemon.log();
  daemon.signal(SIGHUP);
  collect_until(Clock::now() + 14s, [] { return false; });  // the reload waits on the FIFO
  const bool served = serve_config();
  collect_until(Clock::now() + 20s, [&] { return count("READY=1") == 2; });
  close(fd);
  daemon.signal(SIGTERM);
  EXPECT_EQ(daemon.wait(10s), 0) << daemon.log();
  ASSERT_TRUE(served) << daemon.log();
  ASSERT_EQ(count("READY=1"), 2) << daemon.log();
  const auto reloading =
      std::find_if(messages.begin(), messages.end(), [](const Message& m) { return m.text == "RELOADING=1"; });
  ASSERT_NE(reloading, messages.end()) << daemon.log();
  std::vector<Clock::time_point> extended;
  for (auto it = reloading; it != messages.end() && it->text != "READY=1"; ++it)
    if (it->text == "EXTEND_TIMEOUT_USEC=30000000") extended.push_back(it->at);
  ASSERT_GE(extended.size(), 2u) << "one EXTEND_TIMEOUT_USEC in a 14 s reload: the tick did not push it back again";
  // The first comes with RELOADING=1, the next a tick (10 s) later, well within the 30 s given.
  const auto gap = std::chrono::duration<double>(extended[1] - extended[0]).count();
  EXPECT_GT(gap, 8.0);
  EXPECT_LT(gap, 20.0);
}
