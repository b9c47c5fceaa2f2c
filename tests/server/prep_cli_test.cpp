// Guards the meshcast-prep command line: malformed input exits 2 with one line and writes
// nothing; a good run writes a decodable .mcs and prints the JSON summary; --inspect reads it.
#include <gtest/gtest.h>

#include "../temp_dir.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "proto/stream_file.hpp"

namespace {

namespace fs = std::filesystem;

struct ToolRun {
  int code = -1;
  std::string out, err;
};

class PrepCli : public meshcast::testing::TempDirTest {
 protected:
  ToolRun prep(const std::string& args) {
    const auto out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string command = std::string(MESHCAST_BIN_DIR) + "/meshcast-prep " + args + " >" + out.string() +
                                " 2>" + err.string();
    const int status = std::system(command.c_str());
    ToolRun run;
    run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = slurp(out);
    run.err = slurp(err);
    fs::remove(out);
    fs::remove(err);
    return run;
  }
  // Nothing but the inputs the test wrote: no output, no temporary file.
  std::size_t files() const {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir_)) ++n;
    return n;
  }
};

TEST_F(PrepCli, MalformedInputExits2AndWritesNothing) {
  const std::string good_header = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n";
  const struct {
    const char* name;
    std::string text;
  } cases[] = {
      {"truncated.off", good_header + "3 0 1 2\n3 1 3"},
      {"truncated_vertices.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n"},
      {"range.off", good_header + "3 0 1 2\n3 1 3 9\n"},
      {"negative.off", good_header + "3 0 1 2\n3 1 -3 2\n"},
      {"nan.off", "OFF\n4 2 0\n0 0 0\n1 nan 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n"},
      {"nonmanifold.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n"},
      {"empty.off", ""},
      {"notamesh.ply", "hello\n"},
  };
  for (const auto& c : cases) {
    const auto input = write(c.name, c.text);
    const std::size_t before = files();
    const auto run = prep(input + " -o " + (dir_ / "out.mcs").string());
    EXPECT_EQ(run.code, 2) << c.name << ": " << run.err;
    EXPECT_FALSE(fs::exists(dir_ / "out.mcs")) << c.name;
    EXPECT_EQ(files(), before) << c.name << ": a temporary file was left behind";
    EXPECT_TRUE(run.out.empty()) << c.name;
    // One clear line naming the file.
    EXPECT_NE(run.err.find(c.name), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    fs::remove(input);
  }
}

TEST_F(PrepCli, BadUsageExits2) {
  const auto model = std::string(MESHCAST_TEST_DATA) + "/joint.off";
  EXPECT_EQ(prep("").code, 2);
  EXPECT_EQ(prep(model).code, 2);  // no -o
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --quant-bits 40").code, 2);
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --feature-angle -3").code, 2);
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --no-such-option").code, 2);
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --rebuild-tolerance -1").code, 2);
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --check-rounds many").code, 2);
  EXPECT_EQ(prep(model + " -o " + (dir_ / "a.mcs").string() + " --rebuild-tolerance nan").code, 2);
  // An output that cannot be written is said before the decomposition, not after it: one line.
  const auto no_folder = prep(model + " -o " + (dir_ / "no/such/dir/a.mcs").string());
  EXPECT_EQ(no_folder.code, 2);
  EXPECT_EQ(no_folder.err, "meshcast-prep: --output: no such folder: " + (dir_ / "no/such/dir").string() + "\n");
  EXPECT_EQ(prep(model + " -o " + dir_.string()).err, "meshcast-prep: --output: a folder, not a file\n");
  EXPECT_EQ(files(), 0u);
  EXPECT_EQ(prep("--inspect " + model).code, 2);
  const auto help = prep("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--base-faces"), std::string::npos);
  EXPECT_NE(help.out.find("--rebuild-tolerance"), std::string::npos);
}

// A stream file never replaces the input mesh, however the two paths are spelt, nor takes a
// mesh format's name, under which meshcast-server and meshcast-sim would read it as a mesh.
TEST_F(PrepCli, RefusesAnOutputThatIsTheInputOrNamesAMeshFormat) {
  const auto input = (dir_ / "t.off").string();
  fs::copy_file(std::string(MESHCAST_TEST_DATA) + "/tetrahedron.off", input);
  const std::string mesh = slurp(input);
  fs::create_directory_symlink(dir_, dir_ / "here");
  for (const auto& out : {input, (dir_ / "." / "t.off").string(), (dir_ / "here" / "t.off").string()}) {
    const auto run = prep(input + " -o " + out);
    EXPECT_EQ(run.code, 2) << out;
    EXPECT_EQ(run.err, "meshcast-prep: --output " + out + " is the input " + input + ": it would be overwritten\n");
    EXPECT_EQ(slurp(input), mesh) << out;
  }
  for (const char* name : {"out.off", "OUT.PLY", "out.obj", "out.stl"}) {
    const auto out = (dir_ / name).string();
    const auto run = prep(input + " -o " + out);
    EXPECT_EQ(run.code, 2) << name;
    EXPECT_EQ(run.err, "meshcast-prep: --output: " + out + " names a mesh format; stream files end in .mcs\n");
  }
  EXPECT_EQ(names(), (std::vector<std::string>{"here", "t.off"}));
  EXPECT_EQ(slurp(input), mesh);
}

// --base-faces takes what meshcast-server takes, and says so in its words: prep took 1, 2 and 3,
// which the server refuses for the same mesh.
TEST_F(PrepCli, BaseFacesTakesWhatTheServerTakes) {
  const auto model = std::string(MESHCAST_TEST_DATA) + "/tetrahedron.off";
  const auto out = (dir_ / "t.mcs").string();
  for (const std::string n : {"1", "3", "0", "4.5", "many", "4k"}) {
    const auto run = prep(model + " -o " + out + " --base-faces " + n);
    EXPECT_EQ(run.code, 2) << n;
    EXPECT_EQ(run.err, "meshcast-prep: --base-faces: must be a whole number >= 4: " + n + "\n");
  }
  EXPECT_FALSE(fs::exists(out));
  const auto four = prep(model + " -o " + out + " --base-faces 4 --log-level warn");
  EXPECT_EQ(four.code, 0) << four.err;
  EXPECT_TRUE(fs::exists(out));
}

// The summary tells what the check on the decomposition did; --rebuild-tolerance 0 skips it.
TEST_F(PrepCli, ReportsTheCheckOnItsDecomposition) {
  const auto model = std::string(MESHCAST_TEST_DATA) + "/bull.off";
  const auto checked = prep(model + " -o " + (dir_ / "checked.mcs").string() + " --log-level warn");
  ASSERT_EQ(checked.code, 0) << checked.err;
  const auto summary = nlohmann::json::parse(checked.out);
  EXPECT_GT(summary["decompositions"].get<int>(), 1);
  EXPECT_GT(summary["kept_vertices"].get<std::size_t>(), 0u);
  EXPECT_LE(summary["lossless_hausdorff"].get<double>(), 0.01);
  EXPECT_GT(summary["lossless_rms"].get<double>(), 0);

  const auto plain = prep(model + " -o " + (dir_ / "plain.mcs").string() + " --rebuild-tolerance 0 --log-level warn");
  ASSERT_EQ(plain.code, 0) << plain.err;
  const auto unchecked = nlohmann::json::parse(plain.out);
  EXPECT_EQ(unchecked["decompositions"].get<int>(), 1);
  EXPECT_EQ(unchecked["kept_vertices"].get<std::size_t>(), 0u);
  EXPECT_TRUE(unchecked["lossless_hausdorff"].is_null());
}

TEST_F(PrepCli, WritesStreamAndSummary) {
  const auto out = (dir_ / "elephant.mcs").string();
  const auto run =
      prep(std::string(MESHCAST_TEST_DATA) + "/elephant.off -o " + out + " --base-faces 600 --log-level warn");
  ASSERT_EQ(run.code, 0) << run.err;
  const auto summary = nlohmann::json::parse(run.out);
  for (const char* key : {"input_vertices", "input_faces", "base_vertices", "base_faces", "stream_vertices",
                          "feature_edges", "seconds"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_EQ(summary["input_vertices"].get<std::size_t>(),
            summary["base_vertices"].get<std::size_t>() + summary["stream_vertices"].get<std::size_t>());
  // The base mesh grows past the size asked only by the vertices the check keeps in it (a
  // vertex is two faces of a closed mesh).
  EXPECT_LE(summary["base_faces"].get<std::size_t>(), 600u + 2 * summary["kept_vertices"].get<std::size_t>());

  const std::string bytes = slurp(out);
  const auto stream = meshcast::proto::decode_stream_file(
      std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  ASSERT_TRUE(stream.ok());
  EXPECT_EQ(stream->model_name, "elephant");
  EXPECT_EQ(stream->base.faces.size(), summary["base_faces"].get<std::size_t>());
  EXPECT_EQ(stream->vertices.size(), summary["stream_vertices"].get<std::size_t>());
  EXPECT_EQ(stream->chunk_size, stream->base.positions.size());
  EXPECT_EQ(files(), 1u);

  // Same input and options: byte-identical file.
  const auto again = prep(std::string(MESHCAST_TEST_DATA) + "/elephant.off -o " + (dir_ / "again.mcs").string() +
                          " --base-faces 600 --log-level warn");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(slurp(dir_ / "again.mcs"), bytes);

  const auto inspect = prep("--inspect " + out);
  EXPECT_EQ(inspect.code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("elephant"), std::string::npos);
  EXPECT_NE(inspect.out.find(std::to_string(stream->vertices.size())), std::string::npos);
}

TEST_F(PrepCli, ReadsOptionsFromConfigFile) {
  // Without the check, which keeps vertices in the base mesh past the size asked.
  const auto config = write("prep.ini", "base-faces = 300\nchunk-size = 100\nquant-bits = 12\nrebuild-tolerance = 0\n");
  const auto out = (dir_ / "joint.mcs").string();
  const auto run = prep(std::string(MESHCAST_TEST_DATA) + "/mech-holes-shark.off -o " + out + " --config " + config +
                        " --log-level off");
  ASSERT_EQ(run.code, 0) << run.err;
  const std::string bytes = slurp(out);
  const auto stream = meshcast::proto::decode_stream_file(
      std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  ASSERT_TRUE(stream.ok());
  EXPECT_EQ(stream->chunk_size, 100u);
  EXPECT_EQ(stream->quant_bits, 12);
  EXPECT_LE(stream->base.faces.size(), 300u);
}

}  // namespace
