// Guards signed broadcasts end to end on loopback: a forger on the group cannot change a verifying client's mesh
// and is a warning in its log, a client without --verify-key works with a signing server, and a verifying client
// takes nothing unsigned.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "common/mesh_io.hpp"
#include "common/multicast.hpp"
#include "common/signing.hpp"
#include "proto/announce.hpp"
#include "proto/datagram.hpp"
#include "../child_process.hpp"
#include "proto/vertex_packet.hpp"
#include "server/channel.hpp"
#include "server/server_config.hpp"
#include "tests/temp_dir.hpp"

namespace meshcast::client {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kBin = MESHCAST_BIN_DIR;
const std::string kModel = std::string(MESHCAST_TEST_DATA) + "/fandisk.off";

using Child = testing::ChildProcess;

std::string text_of(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json json_of(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  return nlohmann::json::parse(in, nullptr, false);
}

// The strict form of "the same mesh": the same vertex positions, every one, bit for bit,
// and the same number of faces.
struct MeshPrint {
  std::vector<std::array<double, 3>> positions;  // sorted
  std::size_t faces = 0;
  bool operator==(const MeshPrint&) const = default;
};

MeshPrint print_of(const fs::path& path) {
  MeshPrint p;
  auto read = geometry::read_mesh(path.string());
  EXPECT_TRUE(read.ok()) << path << ": " << read.error;
  if (!read.ok()) return p;
  for (const auto v : read.mesh.vertices()) {
    const auto& q = read.mesh.point(v);
    p.positions.push_back({q[0], q[1], q[2]});
  }
  std::sort(p.positions.begin(), p.positions.end());
  p.faces = read.mesh.n_faces();
  return p;
}

class SignedLoopbackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBin + "/meshcast-client")) << "build the meshcast-client target first";
    ASSERT_TRUE(fs::exists(kBin + "/meshcast-server")) << "build the meshcast-server target first";
    dir_ = meshcast::testing::test_temp_dir("meshcast-signed-");
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    key_ = common::SigningKey::generate();
    common::save_key_pair(*key_, path("server.key"), path("server.pub"), false);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // A group of our own (ports 5300-5399 on 239.255.93.x) so parallel suites never meet.
  // A group of its own for each use in this suite: ctest runs these tests side by side in
  // separate processes, so groups derived from the pid could meet (they did: adjacent pids).
  static std::string own_group(int slot) {
    return "239.255.93." + std::to_string(10 + slot) + ":" + std::to_string(5300 + slot);
  }

  std::unique_ptr<Child> server(const std::string& group, const std::vector<std::string>& extra,
                                const std::string& name) {
    std::vector<std::string> argv = {kBin + "/meshcast-server", "--model", kModel, "--group", group,
                                     "--interface", "127.0.0.1", "--log-level", "warn"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Child>(argv, path(name + ".log"));
  }

  std::unique_ptr<Child> client(const std::string& group, const std::vector<std::string>& extra,
                                const std::string& name) {
    std::vector<std::string> argv = {kBin + "/meshcast-client", "--group", group, "--interface", "127.0.0.1",
                                     "--out", path(name), "--status", path(name + ".json"), "--status-every",
                                     "100ms", "--format", "ply"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Child>(argv, path(name + ".log"));
  }

  fs::path dir_;
  std::optional<common::SigningKey> key_;
};

// The forger: the same model and parameters as the server (so the same session id), every
// ANNOUNCE moved (a fake base mesh) and every vertex shifted, framed with a valid CRC and
// signed with its own key.
std::vector<std::vector<std::uint8_t>> forgeries(const server::Settings& settings, std::uint64_t* session_id) {
  auto config = server::make_channel("main", settings);
  const auto forger_key = common::SigningKey::generate();
  config.sign_key = forger_key;
  const auto broadcast = server::prepare_broadcast(config);
  *session_id = broadcast.carousel->session_id();
  std::vector<std::vector<std::uint8_t>> out;
  for (const auto& d : broadcast.carousel->cycle()) {
    auto f = proto::unframe(d);
    EXPECT_TRUE(f);
    std::vector<std::uint8_t> payload;
    if (f->header.type == proto::PacketType::announce) {
      auto a = proto::decode_announce(f->payload);
      EXPECT_TRUE(a);
      const double dx = a->box.max[0] - a->box.min[0];
      a->box.min[0] += 0.5 * dx;
      a->box.max[0] += 0.5 * dx;
      payload = proto::encode_announce(*a);
    } else if (f->header.type == proto::PacketType::vertices) {
      auto p = proto::decode_vertex_packet(f->payload);
      EXPECT_TRUE(p);
      for (auto& v : p->vertices) v.position.y ^= 0x0f0f;
      payload = proto::encode_vertex_packet(*p);
    } else {
      continue;
    }
    auto forged = proto::frame(f->header, payload);
    forger_key.seal(forged);
    EXPECT_TRUE(proto::unframe(forged));  // valid framing and CRC: only the key is wrong
    out.push_back(std::move(forged));
  }
  return out;
}

TEST_F(SignedLoopbackTest, ForgerCannotChangeAVerifyingClientsMesh) {
  const std::string attacked = own_group(0);
  const std::string clean = own_group(1);
  const std::vector<std::string> params = {"--rate", "8M", "--j", "2", "--sign-key", path("server.key")};
  // The forger's copy of the broadcast, built before anything is on the air.
  server::Settings settings{{"model", kModel}, {"group", attacked}, {"interface", "127.0.0.1"},
                            {"rate", "8M"},    {"j", "2"},          {"sign-key", path("server.key")}};
  std::uint64_t forged_session = 0;
  const auto forged = forgeries(settings, &forged_session);
  ASSERT_GT(forged.size(), 10u);

  asio::io_context io;
  std::string error;
  const auto group = common::parse_group(attacked, &error);
  ASSERT_TRUE(group) << error;
  common::SenderOptions options;
  options.interface = "127.0.0.1";
  auto socket = common::open_sender(io, *group, options);
  std::size_t sent = 0;
  auto flood = [&] {
    for (const auto& d : forged) {
      std::error_code ec;
      socket.send(asio::buffer(d), 0, ec);
      if (!ec) ++sent;
    }
  };
  flood();  // the forger is first on the air

  // The same broadcast on a second group with no forger: the reference, taken by a client
  // without --verify-key (so this also shows a plain client works with a signing server).
  auto reference_server = server(clean, params, "reference-server");
  auto reference = client(clean, {"--exit-when", "complete", "--timeout", "30s"}, "reference");
  auto srv = server(attacked, params, "server");
  auto verifying = client(attacked, {"--exit-when", "complete", "--timeout", "30s", "--verify-key", path("server.pub")},
                          "verifying");
  auto plain = client(attacked, {"--exit-when", "complete", "--timeout", "30s"}, "plain");
  const auto started = std::chrono::steady_clock::now();
  const auto deadline = std::chrono::steady_clock::now() + 40s;
  while (!(verifying->done() && plain->done()) && std::chrono::steady_clock::now() < deadline) {
    flood();
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(verifying->wait(1s), 0) << text_of(dir_ / "verifying.log");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(reference->wait(30s), 0) << text_of(dir_ / "reference.log");
  plain->stop();  // it may never complete: the forged announcement can be the one it took

  const auto v = json_of(dir_ / "verifying.json");
  const auto r = json_of(dir_ / "reference.json");
  const auto p = json_of(dir_ / "plain.json");
  char id[17];
  std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(forged_session));
  EXPECT_EQ(v["session"], id) << "the forgeries must carry the real session id, or the test proves nothing";
  EXPECT_EQ(v["state"], "complete");
  EXPECT_GT(v["packets_forged"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(v["packets_unsigned"], 0);
  EXPECT_EQ(v["packets_invalid"], 0);
  // The operator hears of the forgeries, whatever the state: a warning with their count, at most one a minute.
  const auto log = text_of(dir_ / "verifying.log");
  std::size_t warnings = 0;
  for (auto at = log.find("failed signature verification in the last "); at != std::string::npos;
       at = log.find("failed signature verification in the last ", at + 1))
    ++warnings;
  EXPECT_GE(warnings, 1u) << log;
  EXPECT_LE(warnings, 1 + static_cast<std::size_t>(seconds / 60)) << log;
  EXPECT_EQ(r["state"], "complete");
  EXPECT_EQ(r["packets_invalid"], 0);
  EXPECT_EQ(r["packets_forged"], 0);
  EXPECT_EQ(r["session"], v["session"]);

  const auto verified_mesh = print_of(dir_ / "verifying" / "fandisk-latest.ply");
  const auto reference_mesh = print_of(dir_ / "reference" / "fandisk-latest.ply");
  EXPECT_GT(reference_mesh.positions.size(), 6000u);
  EXPECT_TRUE(verified_mesh == reference_mesh) << verified_mesh.positions.size() << " vs "
                                               << reference_mesh.positions.size() << " vertices";
  // The same traffic reached a client that does not verify, and the forger got through to it.
  EXPECT_GT(sent, 0u);
  EXPECT_EQ(p["session"], v["session"]);
  EXPECT_EQ(p["packets_forged"], 0);
  // Real and forged announcements of one session disagree: whichever it took, it dropped the other kind.
  EXPECT_GT(p["packets_invalid"].get<std::uint64_t>(), 0u);
  const auto plain_file = dir_ / "plain" / "fandisk-latest.ply";
  if (fs::exists(plain_file)) {
    EXPECT_FALSE(print_of(plain_file) == reference_mesh) << "the unverified client should have taken forgeries";
  } else {
    EXPECT_NE(p["state"], "complete");
  }
  EXPECT_EQ(srv->stop(), 0);
  EXPECT_EQ(reference_server->stop(), 0);
}

// The client gives up after 6 s: long enough for an ASan server on a busy machine to prepare
// fandisk and send well over ten datagrams.
TEST_F(SignedLoopbackTest, VerifyingClientTakesNothingFromAnUnsignedServer) {
  const std::string group = own_group(2);
  auto srv = server(group, {"--rate", "8M"}, "server");
  // Past 10 s of nothing but refusals the log says why, not only the status file. Counted from
  // the first refusal: under ASan the server takes seconds to prepare the mesh before it sends.
  auto cl = client(group, {"--timeout", "60s", "--verify-key", path("server.pub")}, "c");
  const auto warned = [&] {
    return text_of(dir_ / "c.log").find("warning: datagrams refused for ") != std::string::npos;
  };
  for (const auto deadline = std::chrono::steady_clock::now() + 50s;
       !warned() && !cl->done() && std::chrono::steady_clock::now() < deadline;)
    std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(warned()) << text_of(dir_ / "c.log");
  EXPECT_EQ(cl->stop(), 0) << text_of(dir_ / "c.log");  // still listening: it never got anything
  EXPECT_NE(
      text_of(dir_ / "c.log").find(" unsigned (a sender on the group does not sign: give the server --sign-key"),
      std::string::npos)
      << text_of(dir_ / "c.log");
  const auto s = json_of(dir_ / "c.json");
  EXPECT_EQ(s["state"], "listening");
  EXPECT_GT(s["packets_unsigned"].get<std::uint64_t>(), 10u);
  EXPECT_EQ(s["packets_unsigned"], s["packets_received"]);
  EXPECT_EQ(s["packets_accepted"], 0);
  EXPECT_EQ(s["packets_forged"], 0);
  EXPECT_EQ(s["session"], "");
  EXPECT_FALSE(fs::exists(dir_ / "c" / "fandisk-latest.ply"));
  EXPECT_EQ(srv->stop(), 0);
}

TEST_F(SignedLoopbackTest, BadKeyFilesAreOneLineAndExitTwo) {
  const std::string group = own_group(3);
  {
    std::ofstream(path("short.pub")) << "meshcast-ed25519-public abcd\n";
  }
  auto srv = server(group, {"--sign-key", path("server.pub")}, "server");
  EXPECT_EQ(srv->wait(20s), 2);
  const auto server_log = text_of(dir_ / "server.log");
  EXPECT_NE(server_log.find("other half"), std::string::npos) << server_log;
  EXPECT_EQ(std::count(server_log.begin(), server_log.end(), '\n'), 1) << server_log;
  auto cl = client(group, {"--verify-key", path("short.pub")}, "c");
  EXPECT_EQ(cl->wait(20s), 2);
  const auto client_log = text_of(dir_ / "c.log");
  EXPECT_NE(client_log.find("2 bytes, not 32"), std::string::npos) << client_log;
  EXPECT_EQ(std::count(client_log.begin(), client_log.end(), '\n'), 1) << client_log;
}

TEST_F(SignedLoopbackTest, SimulatorSignsAndVerifiesLikeTheDaemons) {
  ASSERT_TRUE(fs::exists(kBin + "/meshcast-sim")) << "build the meshcast-sim target first";
  common::save_key_pair(common::SigningKey::generate(), path("other.key"), path("other.pub"), false);
  auto sim = [&](const std::string& name, const std::vector<std::string>& extra) {
    std::vector<std::string> argv = {kBin + "/meshcast-sim", kModel, "--cycles", "2"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    Child child(argv, path(name + ".log"));
    EXPECT_EQ(child.wait(60s), 0) << text_of(dir_ / (name + ".log"));
    return nlohmann::json::parse(text_of(dir_ / (name + ".log")), nullptr, false);
  };
  const auto good = sim("good", {"--sign-key", path("server.key"), "--verify-key", path("server.pub")});
  EXPECT_EQ(good["state"], "complete");
  EXPECT_EQ(good["packets_forged"], 0);
  const auto wrong = sim("wrong", {"--sign-key", path("other.key"), "--verify-key", path("server.pub")});
  EXPECT_EQ(wrong["state"], "listening");
  EXPECT_EQ(wrong["packets_forged"], wrong["packets_received"]);
  EXPECT_GT(wrong["packets_received"].get<int>(), 0);
}

}  // namespace
}  // namespace meshcast::client
