// Guards the client on an IPv6 group: a server and three clients (any source, the server's
// address alone, another address alone) in a network namespace of their own (IPv6 multicast
// does not route over lo) on a veth pair: two complete, the third hears nothing. Root only.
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
  const std::string group = "[ff15::4d44]:" + std::to_string(23000 + ::getpid() % 2000);
  auto client = [&](const std::string& name, const std::string& extra) {
    return kBin + "/meshcast-client --group '" + group + "' --interface mc0 --out " + (dir_ / name).string() +
           " --status " + (dir_ / (name + ".json")).string() + " --status-every 100ms --exit-when complete " + extra +
           " --log-level warn 2>" + (dir_ / (name + ".log")).string();
  };
  // The server runs until the clients are done. One joins from any source, one from the
  // server's address alone (MLDv2), and one from an address that sends nothing, which must
  // time out (exit 3). The script's exit code is 0 only if all three did as they should.
  const std::string script =
      kBin + "/meshcast-server --model " + kData + "/fandisk.off --group '" + group +
      "' --interface mc0 --source fd00::1 --rate 8M --j 2 --log-level warn 2>" + (dir_ / "server.log").string() +
      " & server=$!; " + client("ssm", "--source fd00::1 --timeout 30s") + " & ssm=$!; " +
      client("other", "--source fd00::2 --timeout 3s") + " & other=$!; " + client("any", "--timeout 30s") +
      "; code=$?; wait $ssm; ssm_code=$?; wait $other; other_code=$?; kill $server; wait $server; "
      "[ $code = 0 ] && code=$ssm_code; [ $code = 0 ] && [ $other_code != 3 ] && code=4; exit $code";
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
  ASSERT_EQ(WEXITSTATUS(wait_status), 0) << "(4: the client of another source did not time out)\nany source:\n"
                                         << log("any.log") << "source-specific:\n"
                                         << log("ssm.log") << "other source:\n"
                                         << log("other.log") << "server:\n"
                                         << log("server.log");
  for (const std::string name : {"any", "ssm"}) {
    const auto s = nlohmann::json::parse(std::ifstream(dir_ / (name + ".json")));
    EXPECT_EQ(s["state"], "complete") << name;
    EXPECT_GT(s["vertices_total"].get<int>(), 0) << name;
    EXPECT_EQ(s["vertices_received"], s["vertices_total"]) << name;
    EXPECT_TRUE(std::filesystem::exists(dir_ / name / "fandisk-latest.ply")) << name;
  }
  const auto other = nlohmann::json::parse(std::ifstream(dir_ / "other.json"));
  EXPECT_EQ(other["packets_received"], 0) << other;
}

}  // namespace
}  // namespace meshcast::client
