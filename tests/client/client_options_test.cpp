// Guards meshcast-client's options: the defaults, every value read from the command line or a
// config file, and the one-line errors for bad values and unusable folders (exit 2).
#include "client/client_options.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "../temp_dir.hpp"

using namespace meshcast::client;
using namespace std::chrono_literals;

namespace {

std::vector<std::string> with_required(std::vector<std::string> args) {
  args.insert(args.begin(), {"meshcast-client", "--group", "239.255.0.7:5007", "--out", "snapshots"});
  return args;
}

ClientOptions parse(const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  int exit_code = -1;
  const auto options = parse_command_line(static_cast<int>(argv.size()), argv.data(), &exit_code);
  EXPECT_TRUE(options);
  EXPECT_EQ(exit_code, 0);
  return options ? *options : ClientOptions{};
}

// The error for `args` after the required options (`with_required`), or for `args` as they are.
std::string error_of(const std::vector<std::string>& args, bool add_required = true) {
  try {
    parse(add_required ? with_required(args) : args);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ClientOptionsTest, Defaults) {
  const auto o = parse(with_required({}));
  EXPECT_EQ(o.group_text, "239.255.0.7:5007");
  EXPECT_EQ(o.out, "snapshots");
  EXPECT_EQ(o.source, "");
  EXPECT_EQ(o.format, meshcast::geometry::MeshFormat::ply);
  EXPECT_FALSE(o.snapshot_every);
  EXPECT_EQ(o.status_every, 1s);
  EXPECT_EQ(o.exit_when, ExitWhen::never);
  EXPECT_FALSE(o.timeout);
  EXPECT_FALSE(o.roi);
  EXPECT_EQ(o.buffer_bytes, 64u << 20);
  EXPECT_EQ(o.early, EarlyPackets::with_base);
  EXPECT_EQ(o.rcvbuf, 8 << 20);
  EXPECT_EQ(o.queue, 16384u);
  EXPECT_EQ(o.queue_bytes, 64u << 20);
  EXPECT_EQ(o.max_vertices, Rebuilder::kDefaultMaxVertices);
  EXPECT_EQ(o.keep, 100u);
  EXPECT_EQ(o.log_level, "info");
  EXPECT_FALSE(o.verify_key);
  EXPECT_FALSE(o.check);
}

TEST(ClientOptionsTest, EveryValueIsRead) {
  // clang-format off
  const auto o = parse(with_required({"--interface", "127.0.0.1", "--source", "192.0.2.1", "--format", "obj",
                                      "--snapshot-every", "30s", "--status", "s.json", "--metrics", "m.prom",
                                      "--status-every", "250ms", "--exit-when", "complete", "--timeout", "2m",
                                      "--roi", "sphere:1,-2,3.5,0.25", "--buffer", "1M", "--early", "in-turn",
                                      "--rcvbuf", "32M", "--queue", "99", "--queue-memory", "8M",
                                      "--max-vertices", "5000", "--keep", "0", "--log-level", "debug", "--check"}));
  // clang-format on
  EXPECT_EQ(o.interface, "127.0.0.1");
  EXPECT_EQ(o.source, "192.0.2.1");
  EXPECT_EQ(o.format, meshcast::geometry::MeshFormat::obj);
  EXPECT_EQ(o.snapshot_every, 30s);
  EXPECT_EQ(o.status_path, "s.json");
  EXPECT_EQ(o.metrics_path, "m.prom");
  EXPECT_EQ(o.status_every, 250ms);
  EXPECT_EQ(o.exit_when, ExitWhen::complete);
  EXPECT_EQ(o.timeout, 2min);
  ASSERT_TRUE(o.roi);
  EXPECT_EQ(o.roi->shape, RegionOfInterest::Shape::sphere);
  EXPECT_EQ(o.roi->center, meshcast::geometry::Point(1, -2, 3.5));
  EXPECT_EQ(o.roi->radius, 0.25);
  EXPECT_EQ(o.buffer_bytes, 1u << 20);
  EXPECT_EQ(o.early, EarlyPackets::in_turn);
  EXPECT_EQ(o.rcvbuf, 32 << 20);
  EXPECT_EQ(o.queue, 99u);
  EXPECT_EQ(o.queue_bytes, 8u << 20);
  EXPECT_EQ(o.max_vertices, 5000u);
  EXPECT_EQ(o.keep, 0u);
  EXPECT_EQ(o.log_level, "debug");
  EXPECT_TRUE(o.check);
}

TEST(ClientOptionsTest, IPv6Group) {
  EXPECT_EQ(parse({"meshcast-client", "--group", "[ff15::7]:5007", "--out", "o"}).group_text, "[ff15::7]:5007");
}

TEST(ClientOptionsTest, RegionOfInterest) {
  const auto box = parse_roi("box:0,-1,2,1,0,3");
  EXPECT_EQ(box.shape, RegionOfInterest::Shape::box);
  EXPECT_EQ(box.min, meshcast::geometry::Point(0, -1, 2));
  EXPECT_EQ(box.max, meshcast::geometry::Point(1, 0, 3));
  EXPECT_EQ(parse_roi("box:1,1,1,1,1,1").max, meshcast::geometry::Point(1, 1, 1));  // a point: min = max
  for (const std::string bad :
       {"sphere", "sphere:", "sphere:1,2,3", "sphere:1,2,3,0", "sphere:1,2,3,-1", "sphere:1,2,3,4,5", "sphere:1,2,3,4,",
        "sphere:1,,3,4", "sphere:1,2,3,nan", "sphere:1,2,3,inf", "sphere:1,2,3,4x", "box:0,0,0,1,1", "box:1,0,0,0,1,1",
        "cube:0,0,0,1,1,1"}) {
    EXPECT_THROW(parse_roi(bad), UsageError) << bad;
  }
}

TEST(ClientOptionsTest, BadValuesAreOneLine) {
  EXPECT_EQ(error_of({"--snapshot-every", "0"}), "--snapshot-every must be above 0");
  EXPECT_EQ(error_of({"--status-every", "0s"}), "--status-every must be above 0");
  EXPECT_EQ(error_of({"--timeout", "0"}), "--timeout must be above 0");
  EXPECT_EQ(error_of({"--rcvbuf", "2G"}), "--rcvbuf is at most 1G");
  EXPECT_EQ(error_of({"--queue-memory", "64k"}), "--queue-memory is at least 1M");
  EXPECT_EQ(error_of({"--buffer", "63k"}), "--buffer is at least 64k");
  // An empty value would mean none: no snapshots folder, or no verification.
  EXPECT_EQ(error_of({"meshcast-client", "--group", "239.255.0.7:5007", "--out", ""}, false),
            "--out: give a folder for the snapshots");
  EXPECT_EQ(error_of({"--verify-key", ""}),
            "--verify-key: give the server's public key file (an empty path would verify nothing)");
  EXPECT_EQ(error_of({"--roi", "sphere:1,2,3,4,"}), "--roi: not a number: \"\"");
  EXPECT_EQ(error_of({"--verify-key", "/nonexistent/key.pub"}).rfind("--verify-key: ", 0), 0u);
  const std::vector<std::vector<std::string>> rejected_by_cli11 = {
      {"--format", "xyz"},  {"--exit-when", "never"}, {"--early", "now"},     {"--queue", "0"},
      {"--timeout", "-1s"}, {"--buffer", "lots"},     {"--log-level", "loud"}, {"--max-vertices", "3"},
      {"--max-vertices", "-1"}, {"--keep", "-1"}};
  for (const auto& bad : rejected_by_cli11) {
    const auto error = error_of(bad);
    EXPECT_FALSE(error.empty()) << bad[0] << " " << bad[1];
    EXPECT_EQ(error.find('\n'), std::string::npos) << error;
  }
  EXPECT_EQ(error_of({"meshcast-client", "--out", "o", "--group", "10.0.0.1:5000"}, false),
            "--group: not a multicast group: 10.0.0.1");
  EXPECT_EQ(error_of({"meshcast-client", "--out", "o", "--group", "239.1.1.1"}, false),
            "--group: group must be ADDR:PORT: 239.1.1.1");
  EXPECT_EQ(error_of({"meshcast-client", "--out", "o"}, false), "--group is required");
  EXPECT_EQ(error_of({"--source", "239.255.0.8"}), "--source: a source is a sender's unicast address: 239.255.0.8");
  EXPECT_EQ(error_of({"--source", "::1"}), "--source: source ::1 is not of the group's family (239.255.0.7:5007)");
}

TEST(ClientOptionsTest, HelpExitsZero) {
  const char* help[] = {"meshcast-client", "--help"};
  int exit_code = -1;
  ::testing::internal::CaptureStdout();
  EXPECT_FALSE(parse_command_line(2, help, &exit_code));
  EXPECT_NE(::testing::internal::GetCapturedStdout().find("--early"), std::string::npos);
  EXPECT_EQ(exit_code, 0);
}

// The config file takes the long options' names as keys; the command line wins over it.
using ClientConfigFile = meshcast::testing::TempDirTest;

TEST_F(ClientConfigFile, KeysAreTheLongOptions) {
  const auto config = write("client.conf",
                            "group = \"239.255.0.9:6000\"\nout = \"from-file\"\nearly = \"in-turn\"\n"
                            "roi = \"box:0,0,0,1,1,1\"\nsnapshot-every = \"10s\"\n");
  const auto o = parse({"meshcast-client", "--config", config, "--out", "from-command-line"});
  EXPECT_EQ(o.group_text, "239.255.0.9:6000");
  EXPECT_EQ(o.out, "from-command-line");
  EXPECT_EQ(o.early, EarlyPackets::in_turn);
  ASSERT_TRUE(o.roi);
  EXPECT_EQ(o.roi->shape, RegionOfInterest::Shape::box);
  EXPECT_EQ(o.snapshot_every, 10s);
}

// Status and metrics are rewritten every second: a path that cannot be written is refused at
// the start rather than failing at each rewrite.
TEST_F(ClientConfigFile, StatusAndMetricsPathsMustBeWritable) {
  EXPECT_EQ(error_of({"--status", dir_.string()}), "--status: a folder, not a file");
  EXPECT_EQ(error_of({"--metrics", (dir_ / "no" / "m.prom").string()}),
            "--metrics: no such folder: " + (dir_ / "no").string());
  EXPECT_EQ(parse(with_required({"--status", (dir_ / "s.json").string()})).status_path, (dir_ / "s.json").string());
  // Each rewrite of one would replace the other.
  EXPECT_EQ(error_of({"--status", (dir_ / "s.json").string(), "--metrics", (dir_ / "." / "s.json").string()}),
            "--status and --metrics name the same file: " + (dir_ / "s.json").string());
}

TEST_F(ClientConfigFile, AnEmptyVerifyKeyIsAnError) {
  const auto config = write("client.conf", "verify-key = \"\"\n");
  EXPECT_EQ(error_of({"--config", config}),
            "--verify-key: give the server's public key file (an empty path would verify nothing)");
}

TEST_F(ClientConfigFile, AnUnknownKeyIsAnError) {
  const auto config = write("client.conf", "group = \"239.255.0.9:6000\"\nout = \"o\"\nsnapshot-evry = \"10s\"\n");
  EXPECT_EQ(error_of({"--config", config}), "--config: unknown option 'snapshot-evry'");
}

TEST_F(ClientConfigFile, TheShippedExampleIsValid) {
  const auto example = std::string(MESHCAST_SOURCE_DIR) + "/client/meshcast-client.conf.example";
  const auto o = parse({"meshcast-client", "--config", example, "--out", "o"});
  EXPECT_EQ(o.group_text, "239.255.0.1:5000");
}

// Before it joins, the client makes its --out folder and checks the folders it writes in: one
// it cannot use is exit 2 at once, not an error at the first snapshot minutes later.
using ClientStart = meshcast::testing::TempDirTest;

TEST_F(ClientStart, AnOutFolderThatCannotBeMadeIsExit2BeforeJoining) {
  const auto file = write("plain-file", "x");
  const auto err = (dir_ / "stderr.txt").string();
  const auto run = [&](const std::string& out) {
    const std::string command = std::string(MESHCAST_BIN_DIR) + "/meshcast-client --group 239.255.0.7:5007 " +
                                "--interface 127.0.0.1 --timeout 5s --out " + out + " 2>" + err;
    const int status = std::system(command.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run(file + "/snapshots"), 2);
  EXPECT_EQ(slurp(err), "meshcast-client: --out: cannot create " + file + "/snapshots: Not a directory\n");
  EXPECT_EQ(run(file), 2);
}

// Root may write anywhere by access(), /proc included, where no file can be made: --check
// and a run both refuse it at start (exit 2), not with every snapshot failing once joined.
TEST_F(ClientStart, RefusesAnOutFolderWhereNoFileCanBeMade) {
  if (!std::filesystem::is_directory("/proc/self")) GTEST_SKIP() << "no /proc here";
  const auto err = (dir_ / "stderr.txt").string();
  for (const std::string how : {"--check", "--timeout 5s"}) {
    const std::string command = std::string(MESHCAST_BIN_DIR) +
                                "/meshcast-client --group 239.255.0.7:5007 --interface 127.0.0.1 --out /proc " + how +
                                " >/dev/null 2>" + err;
    const int status = std::system(command.c_str());
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2) << how;
    EXPECT_TRUE(slurp(err).starts_with("meshcast-client: --out: cannot write in /proc: ")) << how << ": " << slurp(err);
  }
}

// --check says what a run would do: a relative --out the run would make ("snapshots", as in
// the README) passes, where it once said "--out:  is not a folder"; and so does an IPv6 group
// on lo, where its sender socket once failed ("cannot send to [ff15::1]:5007").
TEST_F(ClientStart, CheckPassesWhereARunWorks) {
  if (slurp("/proc/sys/net/ipv6/conf/lo/disable_ipv6") != "0\n") GTEST_SKIP() << "no IPv6 on lo here";
  const auto out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
  const std::string ipv6 = std::string(MESHCAST_BIN_DIR) + "/meshcast-client --group [ff15::7]:5007 --interface lo " +
                           "--check --out " + (dir_ / "o").string() + " >" + out + " 2>" + err;
  const int status = std::system(ipv6.c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0) << slurp(err);
}

// Whether the client verifies is part of what it would do: the check line says so, with
// the key's fingerprint (the one the server logs), so that a wrong key shows before a run.
TEST_F(ClientStart, CheckSaysWhichKeyItVerifiesWith) {
  const auto key = meshcast::common::SigningKey::generate();
  meshcast::common::save_key_pair(key, (dir_ / "k").string(), (dir_ / "k.pub").string(), false);
  const auto out = (dir_ / "stdout.txt").string();
  const std::string command = std::string(MESHCAST_BIN_DIR) +
                              "/meshcast-client --group 239.255.0.7:5007 --interface 127.0.0.1 --check --out " +
                              (dir_ / "o").string() + " --verify-key " + (dir_ / "k.pub").string() + " >" + out;
  ASSERT_EQ(std::system(command.c_str()), 0);
  EXPECT_NE(slurp(out).find(", accepting only datagrams signed with " + (dir_ / "k.pub").string() + " (fingerprint " +
                            meshcast::common::fingerprint(key.public_key()) + ")"),
            std::string::npos)
      << slurp(out);
}

TEST_F(ClientStart, CheckTakesARelativeOutFolderThatARunWouldMake) {
  const auto out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
  for (const std::string folder : {"snapshots", "new/sub"}) {
    const std::string command = "cd " + dir_.string() + " && " + std::string(MESHCAST_BIN_DIR) +
                                "/meshcast-client --group 239.255.0.7:5007 --interface 127.0.0.1 --check --out " +
                                folder + " >" + out + " 2>" + err;
    const int status = std::system(command.c_str());
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0) << folder << ": " << slurp(err);
    EXPECT_NE(slurp(out).find("write .ply snapshots to " + folder), std::string::npos) << slurp(out);
    EXPECT_FALSE(std::filesystem::exists(dir_ / folder)) << "--check made " << folder;
  }
}
