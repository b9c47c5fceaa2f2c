// Guards the tools' shared edges (common/tool_main.hpp): exit codes and one-line messages, and
// that a tool out of memory says so and exits 1 instead of aborting.
#include "common/tool_main.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <new>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>

#include "../temp_dir.hpp"

namespace {

using meshcast::common::parse_or_help;
using meshcast::common::run_tool;

struct BadUsage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

TEST(RunTool, PassesTheWorksExitCodeThrough) {
  EXPECT_EQ(run_tool<BadUsage>("tool", [] { return 3; }), 3);
}

TEST(RunTool, AUsageErrorIsOneLineAndExit2) {
  ::testing::internal::CaptureStderr();
  const int code =
      run_tool<BadUsage, std::invalid_argument>("tool", []() -> int { throw std::invalid_argument("no"); });
  EXPECT_EQ(code, 2);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "tool: no\n");
}

TEST(RunTool, AnyOtherErrorIsFatalAndExit1) {
  ::testing::internal::CaptureStderr();
  const int code = run_tool<BadUsage>("tool", []() -> int { throw std::bad_alloc(); });
  EXPECT_EQ(code, 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "tool: fatal: std::bad_alloc\n");
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(run_tool("tool", []() -> int { throw BadUsage("not listed as usage here"); }), 1);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "tool: fatal: not listed as usage here\n");
}

TEST(ParseOrHelp, HelpPrintsAndStopsABadOptionThrows) {
  CLI::App app{"test tool", "tool"};
  int n = 0;
  app.add_option("--n", n, "a number")->check(CLI::Range(1, 9));
  const char* help[] = {"tool", "--help"};
  ::testing::internal::CaptureStdout();
  EXPECT_FALSE(parse_or_help<BadUsage>(app, 2, help));
  EXPECT_NE(::testing::internal::GetCapturedStdout().find("--n"), std::string::npos);
  const char* bad[] = {"tool", "--n", "12"};
  EXPECT_THROW(parse_or_help<BadUsage>(app, 3, bad), BadUsage);
  const char* good[] = {"tool", "--n", "4"};
  EXPECT_TRUE(parse_or_help<BadUsage>(app, 3, good));
  EXPECT_EQ(n, 4);
  const char* twice[] = {"tool", "--n", "4", "--n", "5"};
  try {
    parse_or_help<BadUsage>(app, 5, twice);
    ADD_FAILURE() << "--n twice was taken";
  } catch (const BadUsage& e) {
    EXPECT_STREQ(e.what(), "--n: given more than once (it takes one value)");
  }
}

// An argument no option takes is named, in the order given, even where a required option is
// missing too: a typo in the required option's name is the likelier story.
TEST(ParseOrHelp, UnexpectedArgumentsAreNamedInOrder) {
  const auto message = [](std::vector<const char*> argv) {
    CLI::App app{"test tool", "tool"};
    std::string group;
    app.add_option("--group", group, "required")->required();
    try {
      parse_or_help<BadUsage>(app, static_cast<int>(argv.size()), argv.data());
    } catch (const BadUsage& e) {
      return std::string(e.what());
    }
    return std::string("taken");
  };
  EXPECT_EQ(message({"tool", "--group", "g", "--port", "5"}), "The following arguments were not expected: --port 5");
  EXPECT_EQ(message({"tool", "--grup", "g"}), "The following arguments were not expected: --grup g");
  EXPECT_EQ(message({"tool"}), "--group is required");
}

TEST(VersionLine, NamesTheToolTheReleaseAndTheProtocol) {
  EXPECT_TRUE(std::regex_match(meshcast::common::version_line("meshcast-x"),
                               std::regex(R"(meshcast-x [0-9]+\.[0-9]+\.[0-9]+ \(protocol [0-9]+\))")))
      << meshcast::common::version_line("meshcast-x");
}

// A config file's keys are options like the command line's: a key no option takes, or a
// [section] in a tool that has none, is an error that names it, not silently ignored.
using ConfigFile = meshcast::testing::TempDirTest;

TEST_F(ConfigFile, TakesOnlyTheToolsOptions) {
  const auto parse = [&](const std::string& config) {
    CLI::App app{"test tool", "tool"};
    int n = 0, most = 0;
    app.add_option("--n", n, "a number");
    app.add_option("--most-n", most, "another");
    meshcast::common::add_config_option(app);
    const char* argv[] = {"tool", "--config", config.c_str()};
    try {
      parse_or_help<BadUsage>(app, 3, argv);
    } catch (const BadUsage& e) {
      return std::string(e.what());
    }
    return "n = " + std::to_string(n) + (most ? ", most-n = " + std::to_string(most) : "");
  };
  // Keys spelt with '_' as meshcast-server's reader takes them, and an editor's byte order mark.
  EXPECT_EQ(parse(write("underscore.toml", "most_n = 7\nn = 4\n")), "n = 4, most-n = 7");
  EXPECT_EQ(parse(write("bom.toml", "\xEF\xBB\xBFn = 4\n")), "n = 4");
  EXPECT_EQ(parse(write("good.toml", "n = 4\n")), "n = 4");
  EXPECT_EQ(parse(write("typo.toml", "n = 4\nnn = 5\n")), "--config: unknown option 'nn'");
  EXPECT_EQ(parse(write("section.ini", "[extra]\nn = 4\n")),
            "--config: no section [extra] here: the options go at the top");
  EXPECT_EQ(parse(write("value.toml", "n = four\n")), "Could not convert: --n = four");
  EXPECT_EQ(parse(write("twice.toml", "n = 4\nn = 5\n")), "--n: given more than once (it takes one value)");
  // Twice spelt both ways, or with another key between: CLI11 alone kept the first quietly.
  EXPECT_EQ(parse(write("both.toml", "most_n = 4\nmost-n = 5\n")),
            "--most-n: given more than once (it takes one value)");
  EXPECT_EQ(parse(write("apart.toml", "n = 4\nmost-n = 1\nn = 5\n")), "--n: given more than once (it takes one value)");
  // CLI11 takes a key with the option's dashes too: given twice so, it is twice.
  EXPECT_EQ(parse(write("dashes.toml", "n = 4\n--n = 5\n")), "--n: given more than once (it takes one value)");
  EXPECT_EQ(parse(write("dashed.toml", "--most-n = 4\n")), "n = 0, most-n = 4");
}

// Runs a built tool through the shell (`shell_prefix` first: a ulimit, say) in the test's folder;
// its exit code, with stdout and stderr in *out and *err.
class ToolRunTest : public meshcast::testing::TempDirTest {
 protected:
  int run(const std::string& tool_and_args, std::string* out, std::string* err, const std::string& shell_prefix = "") {
    const auto out_path = dir_ / "stdout.txt", err_path = dir_ / "stderr.txt";
    const std::string command = shell_prefix + std::string(MESHCAST_BIN_DIR) + "/" + tool_and_args + " >" +
                                out_path.string() + " 2>" + err_path.string();
    const int status = std::system(command.c_str());
    std::ifstream o(out_path), e(err_path);
    out->assign(std::istreambuf_iterator<char>(o), std::istreambuf_iterator<char>());
    err->assign(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>());
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

// Every tool, the same contract: --help exits 0 with the usage on stdout, --version with
// one line (even where other options are required); an unknown option exits 2 with one line
// on stderr that names the tool.
using ToolCommandLine = ToolRunTest;

TEST_F(ToolCommandLine, HelpAndVersionExit0AndAnUnknownOptionExits2WithOneLine) {
  for (const std::string tool :
       {"meshcast-prep", "meshcast-server", "meshcast-client", "meshcast-sim", "meshcast-compare", "meshcast-keygen"}) {
    std::string out, err;
    EXPECT_EQ(run(tool + " --help", &out, &err), 0) << tool;
    EXPECT_NE(out.find("Usage: " + tool), std::string::npos) << tool << ": " << out;
    EXPECT_EQ(run(tool + " --version", &out, &err), 0) << tool << ": " << err;
    EXPECT_EQ(out, meshcast::common::version_line(tool) + "\n");
    EXPECT_EQ(run(tool + " --no-such-option", &out, &err), 2) << tool;
    EXPECT_EQ(err.rfind(tool + ": ", 0), 0u) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  }
}

// A sample count that would run for hours is refused, not started.
TEST_F(ToolCommandLine, CompareRefusesSampleCountsBeyondItsBound) {
  const std::string model = std::string(MESHCAST_TEST_DATA) + "/tetrahedron.off";
  std::string out, err;
  EXPECT_EQ(run("meshcast-compare " + model + " " + model + " --samples 99999999999", &out, &err), 2) << err;
  EXPECT_EQ(err, "meshcast-compare: --samples: Value 99999999999 not in range 0 to 100000000\n");
  EXPECT_EQ(run("meshcast-compare " + model + " " + model + " --samples 100", &out, &err), 0) << err;
}

// Each option's value as the tool names it: CLI11 adds its own words to the option column
// unless told not to, a validator's description ("--rcvbuf SIZE:SIZE", "--queue N:UINT in
// [1 - 16777216]") or a type for an unnamed value ("MESH TEXT").
TEST_F(ToolCommandLine, HelpNamesEachValueOnce) {
  for (const std::string tool :
       {"meshcast-prep", "meshcast-server", "meshcast-client", "meshcast-sim", "meshcast-compare", "meshcast-keygen"}) {
    std::string out, err;
    ASSERT_EQ(run(tool + " --help", &out, &err), 0) << tool;
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("  ", 0) != 0) continue;
      // The option column ends where CLI11 pads to the help text.
      std::string column = line.substr(2, line.find("  ", 2) - 2);
      if (const auto at = column.find("ADDR:PORT"); at != std::string::npos) column.erase(at, 9);
      EXPECT_EQ(column.find(':'), std::string::npos) << tool << ": " << line;
      std::istringstream words(column);
      for (std::string word; words >> word;)
        for (const char* cli11 : {"TEXT", "UINT", "INT", "FLOAT"}) EXPECT_NE(word, cli11) << tool << ": " << line;
    }
  }
}

// The tools that load whole meshes, given one that does not fit under a 48 MiB address space
// limit (their own start-up needs under 10 MiB). Before common::run_tool, meshcast-prep and
// meshcast-compare died by std::terminate: "terminate called after throwing ...", exit 134.
class ToolOutOfMemory : public ToolRunTest {
 protected:
  void SetUp() override {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no limit fits it";
#endif
    ToolRunTest::SetUp();
    // A 600 x 600 grid: 360k vertices, 718k triangles, about 90 MB as an OpenMesh mesh.
    constexpr int n = 600;
    mesh_ = (dir_ / "grid.off").string();
    std::FILE* f = std::fopen(mesh_.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(f, "OFF\n%d %d 0\n", n * n, 2 * (n - 1) * (n - 1));
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) std::fprintf(f, "%d %d %d\n", x, y, (x * y) % 7);
    for (int y = 0; y + 1 < n; ++y)
      for (int x = 0; x + 1 < n; ++x) {
        const int v = y * n + x;
        std::fprintf(f, "3 %d %d %d\n3 %d %d %d\n", v, v + 1, v + n + 1, v, v + n + 1, v + n);
      }
    std::fclose(f);
  }

  void expect_fatal(const std::string& tool, const std::string& args) {
    std::string out, err;
    EXPECT_EQ(run(tool + " " + args, &out, &err, "ulimit -v 49152 && exec "), 1) << tool << ": " << err;
    EXPECT_EQ(err, tool + ": fatal: std::bad_alloc\n");
  }

  std::string mesh_;
};

TEST_F(ToolOutOfMemory, PrepReportsItAndExits1) {
  expect_fatal("meshcast-prep", mesh_ + " -o " + (dir_ / "out.mcs").string() + " --log-level off");
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out.mcs"));
}

TEST_F(ToolOutOfMemory, CompareReportsItAndExits1) { expect_fatal("meshcast-compare", mesh_ + " " + mesh_); }

TEST_F(ToolOutOfMemory, SimReportsItAndExits1) { expect_fatal("meshcast-sim", mesh_); }

}  // namespace
