// Guards the client on an IPv6 group: a server and a client in a network namespace of their own
// (IPv6 multicast does not route over lo) on a veth pair; the client completes. Root only.
#include <gtest/gtest.h>

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "../temp_dir.hpp"

namespace meshcast::client {
namespace {

const std::string kBin = MESHCAST_BIN_DIR;
const std::string kData = MESHCAST_TEST_DATA;

class ClientIpv6Test : public testing::TempDirTest {};

TEST_F(ClientIpv6Test, CompletesOnAnIpv6GroupInANetworkNamespace) {
  const auto status = dir_ / "status.json";
  const std::string group = "[ff15::4d44]:" + std::to_string(23000 + ::getpid() % 2000);
  // The server runs until the client is done; the script's exit code is the client's.
  const std::string script =
      kBin + "/meshcast-server --model " + kData + "/fandisk.off --group '" + group +
      "' --interface mc0 --rate 8M --j 2 --log-level warn 2>" + (dir_ / "server.log").string() + " & server=$!; " +
      kBin + "/meshcast-client --group '" + group + "' --interface mc0 --out " + (dir_ / "snapshots").string() +
      " --status " + status.string() + " --exit-when complete --timeout 30s --log-level warn 2>" +
      (dir_ / "client.log").string() + "; code=$?; kill $server; wait $server; exit $code";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (unshare(CLONE_NEWNET) != 0 ||
        std::system("ip link set lo up && ip link add mc0 type veth peer name mc1 && ip link set mc0 up && "
                    "ip link set mc1 up && ip -6 addr add fd00::1/64 dev mc0 nodad") != 0)
      _exit(77);
    const auto path = dir_ / "run.sh";
    std::ofstream(path) << script << "\n";
    const int code = std::system(("bash " + path.string()).c_str());
    _exit(WIFEXITED(code) ? WEXITSTATUS(code) : 1);
  }
  int wait_status = 0;
  waitpid(child, &wait_status, 0);
  ASSERT_TRUE(WIFEXITED(wait_status));
  if (WEXITSTATUS(wait_status) == 77) GTEST_SKIP() << "no network namespace here (needs root and ip)";
  auto log = [&](const char* name) {
    std::ifstream in(dir_ / name);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  ASSERT_EQ(WEXITSTATUS(wait_status), 0) << "client:\n" << log("client.log") << "server:\n" << log("server.log");
  const auto s = nlohmann::json::parse(std::ifstream(status));
  EXPECT_EQ(s["state"], "complete");
  EXPECT_GT(s["vertices_total"].get<int>(), 0);
  EXPECT_EQ(s["vertices_received"], s["vertices_total"]);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "snapshots" / "fandisk-latest.ply"));
}

}  // namespace
}  // namespace meshcast::client
