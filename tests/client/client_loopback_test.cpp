// Guards the daemons together on loopback multicast: late tune-in, loss, server restart, SIGTERM (with a model and
// before one), noise, a rebuild that falls behind, and a status file that cannot be rewritten for a while.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "common/mesh_io.hpp"
#include "common/multicast.hpp"
#include "common/surface_distance.hpp"
#include "proto/datagram.hpp"
#include "../child_process.hpp"
#include "tests/temp_dir.hpp"

namespace meshcast::client {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kBin = MESHCAST_BIN_DIR;
const std::string kData = MESHCAST_TEST_DATA;

using Process = testing::ChildProcess;

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  return nlohmann::json::parse(in, nullptr, false);
}

std::string log_of(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Polls a status file until `pred` holds or the time is up.
template <class Pred>
nlohmann::json wait_status(const fs::path& path, Pred pred, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  nlohmann::json j;
  while (std::chrono::steady_clock::now() < deadline) {
    j = read_json(path);
    if (j.is_object() && pred(j)) return j;
    std::this_thread::sleep_for(50ms);
  }
  return j;
}

class LoopbackFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBin + "/meshcast-client")) << "build the meshcast-client target first";
    ASSERT_TRUE(fs::exists(kBin + "/meshcast-server")) << "build the meshcast-server target first";
    dir_ = meshcast::testing::test_temp_dir("meshcast-loopback-");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A group and port of our own, so parallel runs and other suites do not meet.
    static int serial = 0;
    const int n = (::getpid() * 7 + serial++) % 250 + 1;
    port_ = 21000 + (::getpid() % 8000) + serial;
    group_ = "239.255.66." + std::to_string(n) + ":" + std::to_string(port_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  std::unique_ptr<Process> server(const std::string& model, const std::vector<std::string>& extra,
                                  const std::string& name = "server") {
    std::vector<std::string> argv = {kBin + "/meshcast-server", "--model", model, "--group", group_,
                                     "--interface", "127.0.0.1", "--log-level", "warn"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, (dir_ / (name + ".log")).string());
  }

  std::unique_ptr<Process> client(const std::string& name, const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {kBin + "/meshcast-client", "--group", group_, "--interface", "127.0.0.1",
                                     "--out", (dir_ / name).string(), "--status",
                                     (dir_ / (name + ".json")).string(), "--status-every", "100ms"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, (dir_ / (name + ".log")).string());
  }

  fs::path dir_;
  std::string group_;
  int port_ = 0;
};

double hausdorff(const fs::path& snapshot, const geometry::Mesh& reference) {
  auto rebuilt = geometry::read_mesh(snapshot.string());
  if (!rebuilt.ok()) return 1e9;
  return geometry::surface_distance(rebuilt.mesh, reference).hausdorff;
}

class ServerAndClientsLoopbackTest : public LoopbackFixture {};

TEST_F(ServerAndClientsLoopbackTest, ThreeClientsStartedAtDifferentMomentsAllComplete) {
  const std::string model = kData + "/fandisk.off";
  auto srv = server(model, {"--rate", "2M", "--j", "3"});
  std::vector<std::unique_ptr<Process>> clients;
  for (int i = 0; i < 3; ++i) {
    // 0, 170 and 340 ms apart: each tunes in at another point of the ~250 ms cycle.
    std::this_thread::sleep_for(170ms);
    clients.push_back(client("c" + std::to_string(i), {"--exit-when", "complete", "--timeout", "30s"}));
  }
  auto reference = geometry::read_mesh(model);
  ASSERT_TRUE(reference.ok());
  std::vector<nlohmann::json> status;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "c" + std::to_string(i);
    ASSERT_EQ(clients[i]->wait(40s), 0) << log_of(dir_ / (name + ".log"));
    status.push_back(read_json(dir_ / (name + ".json")));
    const auto& s = status.back();
    EXPECT_EQ(s["state"], "complete") << name;
    EXPECT_EQ(s["vertices_received"], s["vertices_total"]) << name;
    EXPECT_GT(s["vertices_total"].get<int>(), 0) << name;
    EXPECT_GT(s["seconds_to_base"].get<double>(), 0) << name;
    EXPECT_GE(s["seconds_to_complete"].get<double>(), s["seconds_to_base"].get<double>()) << name;
    EXPECT_EQ(s["packets_invalid"], 0) << name;
    EXPECT_EQ(s["queue_drops"], 0) << name;
    EXPECT_GT(s["session_bytes"].get<std::size_t>(), 0u) << name;  // what it has of the session: its bitmaps
    const auto latest = dir_ / name / "fandisk-latest.ply";
    ASSERT_TRUE(fs::exists(latest)) << name;
    EXPECT_LT(hausdorff(latest, reference.mesh), 0.005) << name;
    // Nothing came after the complete snapshot: the exit writes none, and says which file holds the model.
    const auto log = log_of(dir_ / (name + ".log"));
    EXPECT_NE(log.find("snapshot (exit): " + (dir_ / name).string() + "/fandisk-000"), std::string::npos) << log;
    EXPECT_NE(log.find(" already holds the last state"), std::string::npos) << log;
  }
  for (int i = 1; i < 3; ++i) {
    EXPECT_EQ(status[i]["session"], status[0]["session"]);
    EXPECT_EQ(status[i]["vertices_total"], status[0]["vertices_total"]);
    EXPECT_EQ(status[i]["mesh_vertices"], status[0]["mesh_vertices"]);
  }
  EXPECT_EQ(srv->stop(), 0);
}

class DropLoopbackTest : public LoopbackFixture {};

TEST_F(DropLoopbackTest, EveryClientCompletesDespiteThirtyPercentLoss) {
  const std::string model = kData + "/fandisk.off";
  auto srv = server(model, {"--rate", "4M", "--j", "2", "--drop", "0.3", "--seed", "5"});
  std::vector<std::unique_ptr<Process>> clients;
  for (int i = 0; i < 3; ++i) {
    std::this_thread::sleep_for(100ms);
    clients.push_back(client("c" + std::to_string(i), {"--exit-when", "complete", "--timeout", "40s"}));
  }
  for (int i = 0; i < 3; ++i) {
    const std::string name = "c" + std::to_string(i);
    ASSERT_EQ(clients[i]->wait(50s), 0) << log_of(dir_ / (name + ".log"));
    const auto s = read_json(dir_ / (name + ".json"));
    EXPECT_EQ(s["state"], "complete");
    EXPECT_EQ(s["vertices_received"], s["vertices_total"]);
    // The loss is visible in the sequence gaps, and extra cycles brought copies.
    EXPECT_GT(s["packets_lost_estimate"].get<int>(), 0);
    EXPECT_GT(s["packets_duplicate"].get<int>(), 0);
  }
  EXPECT_EQ(srv->stop(), 0);
}

class SessionChangeLoopbackTest : public LoopbackFixture {};

TEST_F(SessionChangeLoopbackTest, RestartWithAnotherModelKeepsTheOldFinalSnapshot) {
  auto srv = server(kData + "/fandisk.off", {"--rate", "4M"});
  auto cl = client("c", {"--timeout", "60s"});
  const auto status = dir_ / "c.json";
  auto first = wait_status(status, [](const auto& j) { return j["state"] == "complete"; }, 30s);
  ASSERT_EQ(first["state"], "complete") << log_of(dir_ / "c.log");
  const auto first_vertices = first["mesh_vertices"].get<std::size_t>();
  EXPECT_EQ(srv->stop(), 0);

  auto next = server(kData + "/elephant.off", {"--rate", "4M"}, "server2");
  auto second = wait_status(
      status, [&](const auto& j) { return j["session"] != first["session"] && j["state"] == "complete"; }, 40s);
  EXPECT_EQ(second["state"], "complete") << log_of(dir_ / "c.log");
  EXPECT_EQ(second["model"], "elephant");
  EXPECT_EQ(second["sessions"], 2);
  EXPECT_EQ(cl->stop(), 0);
  EXPECT_EQ(next->stop(), 0);

  auto old = geometry::read_mesh((dir_ / "c" / "fandisk-latest.ply").string());
  ASSERT_TRUE(old.ok()) << old.error;
  EXPECT_EQ(old.mesh.n_vertices(), first_vertices);
  auto now = geometry::read_mesh((dir_ / "c" / "elephant-latest.ply").string());
  ASSERT_TRUE(now.ok()) << now.error;
  EXPECT_EQ(now.mesh.n_vertices(), second["mesh_vertices"].get<std::size_t>());
}

// SIGTERM, and SIGHUP (a closed terminal) alike.
class StopSignalLoopbackTest : public LoopbackFixture, public ::testing::WithParamInterface<int> {};

INSTANTIATE_TEST_SUITE_P(Signals, StopSignalLoopbackTest, ::testing::Values(SIGTERM, SIGHUP),
                         [](const auto& info) { return std::string(sigabbrev_np(info.param)); });

TEST_P(StopSignalLoopbackTest, DuringTheBuildItLeavesAValidFinalSnapshot) {
  // Slow enough that the build takes seconds.
  auto srv = server(kData + "/fandisk.off", {"--rate", "150k", "--j", "2"});
  auto cl = client("c", {"--timeout", "60s"});
  const auto status = dir_ / "c.json";
  auto building = wait_status(
      status,
      [](const auto& j) { return j["state"] == "building" && j["vertices_received"].template get<int>() > 500; }, 30s);
  ASSERT_EQ(building["state"], "building") << log_of(dir_ / "c.log");
  // Signals a daemon has no use for do not kill it: SIGUSR1 is the client's snapshot signal,
  // and `pkill -USR1 meshcast` reaches the server too.
  for (const int ignored : {SIGUSR1, SIGUSR2, SIGPIPE}) srv->signal(ignored);
  for (const int ignored : {SIGUSR2, SIGPIPE}) cl->signal(ignored);
  EXPECT_FALSE(srv->wait(300ms)) << "the server died of it: exit " << srv->wait(0ms).value_or(-1);
  EXPECT_FALSE(cl->wait(0ms)) << "the client died of it: exit " << cl->wait(0ms).value_or(-1);
  EXPECT_EQ(cl->stop(GetParam()), 0);
  const auto last = read_json(status);
  EXPECT_EQ(last["state"], "building");
  auto snapshot = geometry::read_mesh((dir_ / "c" / "fandisk-latest.ply").string());
  ASSERT_TRUE(snapshot.ok()) << snapshot.error;
  // The final snapshot holds everything received up to the signal, not only the base.
  EXPECT_EQ(snapshot.mesh.n_vertices(), last["mesh_vertices"].get<std::size_t>());
  EXPECT_GT(snapshot.mesh.n_vertices(), 1000u);
  EXPECT_EQ(srv->stop(), 0);
}

// No server: a SIGUSR1 or a stop before any base mesh says so, and writes nothing, rather
// than promise a snapshot that never comes (SIGUSR1 was once ignored without a word).
TEST_P(StopSignalLoopbackTest, BeforeTheBaseMeshItSaysThereIsNothingToWrite) {
  auto cl = client("c", {"--timeout", "60s"});
  const auto status = wait_status(dir_ / "c.json", [](const auto&) { return true; }, 10s);
  ASSERT_EQ(status["state"], "listening") << log_of(dir_ / "c.log");
  cl->signal(SIGUSR1);
  const std::string asked = "snapshot (SIGUSR1): none to write, no base mesh yet (state listening)\n";
  for (int i = 0; i < 250 && log_of(dir_ / "c.log").find(asked) == std::string::npos; ++i)
    std::this_thread::sleep_for(20ms);
  EXPECT_NE(log_of(dir_ / "c.log").find(asked), std::string::npos) << log_of(dir_ / "c.log");
  EXPECT_EQ(cl->stop(GetParam()), 0);
  const std::string log = log_of(dir_ / "c.log");
  EXPECT_NE(log.find("signal " + std::to_string(GetParam()) + " (" + strsignal(GetParam()) + "): stopping\n"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("snapshot (exit): none to write, no base mesh yet (state listening)\n"), std::string::npos)
      << log;
  EXPECT_EQ(log.find("final snapshot"), std::string::npos) << log;
  for (const auto& entry : fs::directory_iterator(dir_ / "c"))
    EXPECT_EQ(entry.path().filename(), ".meshcast-client.lock");  // and no snapshot
}

class OutFolderLoopbackTest : public LoopbackFixture {};

// Two clients on one --out numbered, pruned and renamed over each other's snapshots (their
// temporary names are fixed): the second is refused at start, naming the first, and its
// --check says so too. Once the first has gone, the folder is free again.
TEST_F(OutFolderLoopbackTest, ASecondClientOnTheSameOutFolderIsRefused) {
  auto first = client("c", {"--timeout", "60s"});
  ASSERT_EQ(wait_status(dir_ / "c.json", [](const auto&) { return true; }, 10s)["state"], "listening");
  const std::vector<std::string> second = {kBin + "/meshcast-client", "--group", group_, "--interface", "127.0.0.1",
                                           "--out", (dir_ / "c").string(), "--timeout", "5s"};
  for (const bool check : {false, true}) {
    auto argv = second;
    if (check) argv.push_back("--check");
    Process refused(argv, (dir_ / "second.log").string());
    EXPECT_EQ(refused.wait(10s), 2) << check;
    const std::string said = log_of(dir_ / "second.log");
    const std::string expected = "meshcast-client: --out: " + (dir_ / "c").string() + " is in use by another ";
    EXPECT_NE(said.find(expected + "meshcast-client (pid "), std::string::npos)
        << said;
  }
  EXPECT_EQ(first->stop(), 0);
  auto argv = second;
  argv.push_back("--check");
  Process checked(argv, (dir_ / "second.log").string());
  EXPECT_EQ(checked.wait(10s), 0) << log_of(dir_ / "second.log");
}

class NoiseLoopbackTest : public LoopbackFixture {
 protected:
  // Sends noise into the group from `source` (empty: the interface's own address) while the
  // client runs, 40 s at most: random bytes, truncated frames, and well-framed packets of nonsense.
  std::size_t send_noise_while_running(Process& cl, const std::string& source) {
    asio::io_context io;
    std::string error;
    const auto group = common::parse_group(group_, &error);
    EXPECT_TRUE(group) << error;
    if (!group) return 0;
    common::SenderOptions options;
    options.interface = "127.0.0.1";
    options.source = source;
    auto socket = common::open_sender(io, *group, options);
    std::mt19937 rng(11);
    std::size_t sent = 0;
    const auto deadline = std::chrono::steady_clock::now() + 40s;
    while (cl.running() && !cl.wait(0ms) && std::chrono::steady_clock::now() < deadline) {
      for (int k = 0; k < 20; ++k) {
        std::vector<std::uint8_t> payload(1 + rng() % 1100);
        for (auto& b : payload) b = static_cast<std::uint8_t>(rng());
        std::vector<std::uint8_t> datagram;
        switch (k % 3) {
          case 0:
            datagram = payload;
            break;
          case 1:
            datagram = proto::frame({proto::PacketType::vertices, 0, rng(), 0}, payload);
            break;
          case 2:
            datagram = proto::frame({proto::PacketType::base, 0, 1, 0}, payload);
            datagram.resize(datagram.size() / 2);
            break;
        }
        std::error_code ec;
        socket.send(asio::buffer(datagram), 0, ec);
        if (!ec) ++sent;
      }
      std::this_thread::sleep_for(20ms);
    }
    return sent;
  }

  // A server, and a client that completes while noise comes from `noise_source`: its status.
  // `source` goes to both daemons (--source), to make the client's join source-specific.
  nlohmann::json complete_under_noise(const std::vector<std::string>& source, const std::string& noise_source) {
    std::vector<std::string> server_args = {"--rate", "1M", "--j", "2"};
    std::vector<std::string> client_args = {"--exit-when", "complete", "--timeout", "40s"};
    server_args.insert(server_args.end(), source.begin(), source.end());
    client_args.insert(client_args.end(), source.begin(), source.end());
    auto srv = server(kData + "/fandisk.off", server_args);
    auto cl = client("c", client_args);
    EXPECT_GT(send_noise_while_running(*cl, noise_source), 0u);
    EXPECT_EQ(cl->wait(5s), 0) << log_of(dir_ / "c.log");
    const auto s = read_json(dir_ / "c.json");
    EXPECT_EQ(s["state"], "complete");
    EXPECT_EQ(s["vertices_received"], s["vertices_total"]);
    EXPECT_EQ(srv->stop(), 0);
    return s;
  }
};

TEST_F(NoiseLoopbackTest, GarbageInTheGroupIsCountedAndTheClientCompletes) {
  const auto s = complete_under_noise({}, "");
  EXPECT_GT(s["packets_invalid"].get<int>(), 0);
}

// With --source the kernel keeps the noise of another sender (127.0.0.2, also on lo) away
// from the client: it completes and has seen no invalid datagram at all.
TEST_F(NoiseLoopbackTest, ASourceSpecificClientNeverSeesAnotherSendersNoise) {
  const auto s = complete_under_noise({"--source", "127.0.0.1"}, "127.0.0.2");
  EXPECT_EQ(s["packets_invalid"].get<int>(), 0);
  EXPECT_NE(log_of(dir_ / "c.log").find("from 127.0.0.1 on 127.0.0.1"), std::string::npos);
}

class SlowRebuildLoopbackTest : public LoopbackFixture {};

// A rebuild that cannot keep up (a queue of one datagram, bunny00 at 50 Mbit/s: it inserts for
// a second or more) loses datagrams at the queue: the status counts them, and the log says so,
// at most once every 10 s however many status ticks (every 100 ms) see new drops.
TEST_F(SlowRebuildLoopbackTest, DropsAtAFullQueueAreCountedAndLogged) {
  auto srv = server(kData + "/bunny00.off", {"--rate", "50M", "--j", "2"});
  auto cl = client("c", {"--queue", "1", "--exit-when", "complete", "--timeout", "60s"});
  const auto status = dir_ / "c.json";
  const auto count_warnings = [&] {
    const std::string log = log_of(dir_ / "c.log");
    std::size_t n = 0;
    for (auto at = log.find("falling behind: "); at != std::string::npos; at = log.find("falling behind: ", at + 1))
      ++n;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (count_warnings() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  const auto first = std::chrono::steady_clock::now();
  const auto at_first = read_json(status);
  ASSERT_EQ(count_warnings(), 1u) << log_of(dir_ / "c.log");
  EXPECT_EQ(cl->wait(60s), 0) << log_of(dir_ / "c.log");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - first).count();
  const auto last = read_json(status);
  EXPECT_EQ(last["state"], "complete");
  // Datagrams went on being dropped after the first line, on several ticks...
  ASSERT_TRUE(at_first.is_object());
  EXPECT_GT(last["queue_drops"].get<int>(), at_first["queue_drops"].get<int>());
  // ...and still one line per 10 s.
  EXPECT_LE(count_warnings(), 1 + static_cast<std::size_t>(seconds / 10)) << log_of(dir_ / "c.log");
  EXPECT_NE(log_of(dir_ / "c.log").find("datagrams dropped at the full queue (--queue, --queue-memory)"),
            std::string::npos);
  EXPECT_EQ(srv->stop(), 0);
}

class StatusFailureLoopbackTest : public LoopbackFixture {};

// The status file's folder goes away under a running client (an unmounted volume, say) and
// comes back: one warning when the rewrites start failing, not one per rewrite (every 100 ms
// here), and one line when they work again.
TEST_F(StatusFailureLoopbackTest, AFailingRewriteIsLoggedWhenItStartsAndWhenItEnds) {
  const auto folder = dir_ / "run";
  const auto status = folder / "status.json";
  fs::create_directories(folder);
  Process cl({kBin + "/meshcast-client", "--group", group_, "--interface", "127.0.0.1", "--out", (dir_ / "c").string(),
              "--status", status.string(), "--metrics", (folder / "client.prom").string(), "--status-every", "100ms",
              "--timeout", "3s"},
             (dir_ / "c.log").string());
  ASSERT_TRUE(wait_status(status, [](const auto&) { return true; }, 10s).is_object()) << log_of(dir_ / "c.log");
  fs::remove_all(folder);
  std::this_thread::sleep_for(1s);  // about 10 rewrites fail
  fs::create_directories(folder);
  EXPECT_EQ(cl.wait(20s), 3);  // no server: it times out
  const std::string log = log_of(dir_ / "c.log");
  const auto count = [&](const std::string& text) {
    std::size_t n = 0;
    for (auto at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    return n;
  };
  // Named after both files, so that a search for either finds it.
  EXPECT_EQ(count("warning: status and metrics: "), 1u) << log;
  EXPECT_EQ(count("status and metrics: written again"), 1u) << log;
  EXPECT_TRUE(read_json(status).is_object());
}

class MaxVerticesLoopbackTest : public LoopbackFixture {};

// Past --max-vertices the rest of the stream is counted, not rebuilt, and the warning says how
// many vertices the mesh will have: the base mesh, larger than the cap here, goes in whole.
TEST_F(MaxVerticesLoopbackTest, TheWarningCountsTheWholeBaseMesh) {
  auto srv = server(kData + "/fandisk.off", {"--rate", "8M"});
  auto cl = client("c", {"--max-vertices", "100", "--exit-when", "complete", "--timeout", "30s"});
  EXPECT_EQ(cl->wait(40s), 0) << log_of(dir_ / "c.log");
  const auto status = read_json(dir_ / "c.json");
  const std::string log = log_of(dir_ / "c.log");
  EXPECT_NE(log.find("warning: fandisk has 6475 vertices: only the first " +
                     std::to_string(status["mesh_vertices"].get<std::size_t>()) + " are rebuilt"),
            std::string::npos)
      << log;
  EXPECT_GT(status["mesh_vertices"].get<std::size_t>(), 100u);
  EXPECT_EQ(status["mesh_vertices"].get<std::size_t>() + status["vertices_over_cap"].get<std::size_t>(), 6475u);
  EXPECT_EQ(srv->stop(), 0);
}

class SnapshotFailureLoopbackTest : public LoopbackFixture {};

// A client that could not write the model's last state exits 1, not 0 as if all were well:
// here a folder where the numbered snapshots' temporary goes makes every snapshot fail. The
// failure is a warning when it starts, not one at every --snapshot-every, and it is counted.
TEST_F(SnapshotFailureLoopbackTest, AFinalSnapshotThatFailsIsExit1) {
  fs::create_directories(dir_ / "c" / ".fandisk-000001.ply.tmp" / "sub");
  auto srv = server(kData + "/fandisk.off", {"--rate", "8M"});
  auto cl = client("c", {"--exit-when", "complete", "--timeout", "30s", "--snapshot-every", "50ms"});
  EXPECT_EQ(cl->wait(40s), 1) << log_of(dir_ / "c.log");
  const std::string log = log_of(dir_ / "c.log");
  EXPECT_NE(log.find("warning: snapshot: (base) failed: "), std::string::npos) << log;
  EXPECT_EQ(log.find("warning: snapshot: (", log.find("warning: snapshot: (") + 1), std::string::npos) << log;
  EXPECT_NE(log.find("error: exiting without the model's last state on disk: its final snapshot could not be "
                     "written (" + (dir_ / "c" / ".fandisk-000001.ply.tmp").string() + ": cannot open for writing"),
            std::string::npos)
      << log;
  const auto status = read_json(dir_ / "c.json");
  EXPECT_EQ(status["state"], "complete");
  EXPECT_EQ(status["snapshots_written"], 0);
  EXPECT_GE(status["snapshots_failed"].get<int>(), 2);  // the base's, the exit's
  EXPECT_EQ(srv->stop(), 0);
}

// A folder in the way of the latest name: each state still goes to one numbered file, counted
// and named in the status (it once went to a new numbered file at every --snapshot-every,
// with none counted), and the exit says where the last state is (exit 1: the latest name,
// which viewers read, lags behind).
TEST_F(SnapshotFailureLoopbackTest, ALatestNameInTheWayStillLeavesTheLastStateOnDisk) {
  fs::create_directories(dir_ / "c" / "fandisk-latest.ply" / "sub");
  auto srv = server(kData + "/fandisk.off", {"--rate", "8M"});
  auto cl = client("c", {"--exit-when", "complete", "--timeout", "30s", "--snapshot-every", "50ms"});
  EXPECT_EQ(cl->wait(40s), 1) << log_of(dir_ / "c.log");
  const std::string log = log_of(dir_ / "c.log");
  const auto status = read_json(dir_ / "c.json");
  const std::string last = status["last_snapshot"];
  EXPECT_NE(log.find("error: exiting with the model's last state in " + last + ", but not under " +
                     (dir_ / "c" / "fandisk-latest.ply").string()),
            std::string::npos)
      << log;
  std::size_t numbered = 0;
  for (const auto& entry : fs::directory_iterator(dir_ / "c"))
    numbered += entry.path().filename().string().starts_with("fandisk-0");
  EXPECT_EQ(numbered, status["snapshots_written"].get<std::size_t>());
  EXPECT_EQ(status["snapshots_failed"], status["snapshots_written"]);
  auto mesh = geometry::read_mesh(last);
  ASSERT_TRUE(mesh.ok()) << mesh.error;
  EXPECT_EQ(mesh.mesh.n_vertices(), 6475u);
  EXPECT_EQ(srv->stop(), 0);
}

}  // namespace
}  // namespace meshcast::client
