// Guards meshcast-sim end to end: the offline broadcast completes, loses what it is told to, and reports honestly.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "client/loss_model.hpp"
#include "common/mesh_io.hpp"
#include "proto/stream_file.hpp"
#include "server/decompose/decomposer.hpp"

namespace meshcast::client {
namespace {

namespace fs = std::filesystem;

const std::string kSim = std::string(MESHCAST_BIN_DIR) + "/meshcast-sim";
const std::string kFandisk = std::string(MESHCAST_TEST_DATA) + "/fandisk.off";

struct Run {
  int exit_code = -1;
  std::string out;
  nlohmann::json json;
};

Run sim(const std::string& arguments) {
  Run run;
  const std::string command = kSim + " " + arguments + " 2>/dev/null";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return run;
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) run.out.append(buffer, n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (run.exit_code == 0) run.json = nlohmann::json::parse(run.out, nullptr, false);
  return run;
}

class SimTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kSim)) << kSim << " is missing: build the meshcast-sim target first";
    ASSERT_TRUE(fs::exists(kFandisk)) << kFandisk;
  }
};

TEST_F(SimTest, LosslessBroadcastCompletesInOneCycleWithLowError) {
  const auto r = sim(kFandisk + " --reference " + kFandisk);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto& j = r.json;
  for (const char* field : {"packets_sent", "packets_received", "vertices_received", "vertices_inserted",
                            "insert_seconds", "vertices_per_second", "hausdorff", "rms"})
    EXPECT_TRUE(j.contains(field)) << field;
  EXPECT_EQ(j["state"], "complete");
  EXPECT_EQ(j["packets_sent"], j["packets_per_cycle"]);
  EXPECT_EQ(j["packets_received"], j["packets_sent"]);
  EXPECT_EQ(j["vertices_received"], j["stream_vertices"]);
  EXPECT_EQ(j["vertices_over_cap"], 0);
  EXPECT_GT(j["vertices_inserted"].get<double>(), 0.95 * j["stream_vertices"].get<double>());
  EXPECT_LT(j["hausdorff"].get<double>(), 0.01);
  EXPECT_LT(j["rms"].get<double>(), 0.001);
  EXPECT_EQ(j["packets_lost_estimate"], 0);
}

// Models whose base mesh bridges a gap or a concave part rebuilt, with every vertex received,
// 4-8% of the diagonal off until prep checked its decomposition (server/decompose/
// checked_decomposition.hpp); with the check, every libcgal-demo model is within 1%
// (bench/models). Without it these three are not: the test shows the check doing it.
TEST_F(SimTest, CheckedDecompositionRebuildsModelsWithGapsLosslessly) {
  for (const char* name : {"bull", "femur", "mannequin-devil"}) {
    const auto model = std::string(MESHCAST_TEST_DATA) + "/" + name + ".off";
    const auto checked = sim(model + " --reference " + model + " --lossless-base");
    ASSERT_EQ(checked.exit_code, 0) << name;
    EXPECT_LE(checked.json["hausdorff"].get<double>(), 0.01) << name;
    EXPECT_LE(checked.json["rms"].get<double>(), 0.001) << name;
    const auto unchecked = sim(model + " --reference " + model + " --lossless-base --rebuild-tolerance 0");
    ASSERT_EQ(unchecked.exit_code, 0) << name;
    EXPECT_GT(unchecked.json["hausdorff"].get<double>(), 0.02) << name;
  }
}

TEST_F(SimTest, LossyBroadcastCompletesAfterExtraCyclesAndLosesAboutP) {
  const auto r = sim(kFandisk + " --loss 0.3 --seed 3 --cycles 30");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto& j = r.json;
  EXPECT_EQ(j["state"], "complete");
  EXPECT_EQ(j["vertices_received"], j["stream_vertices"]);
  EXPECT_GT(j["cycles_to_complete"].get<double>(), 1.0);
  const double kept = j["packets_received"].get<double>() / j["packets_sent"].get<double>();
  EXPECT_NEAR(kept, 0.7, 0.12);
  EXPECT_GT(j["packets_duplicate"].get<int>(), 0);
}

TEST_F(SimTest, SameSeedSameResult) {
  const auto a = sim(kFandisk + " --loss 0.5 --burst 4 --seed 9 --j 3 --tune-in 0.4 --cycles 2");
  const auto b = sim(kFandisk + " --loss 0.5 --burst 4 --seed 9 --j 3 --tune-in 0.4 --cycles 2");
  const auto c = sim(kFandisk + " --loss 0.5 --burst 4 --seed 10 --j 3 --tune-in 0.4 --cycles 2");
  ASSERT_EQ(a.exit_code, 0);
  ASSERT_EQ(b.exit_code, 0);
  ASSERT_EQ(c.exit_code, 0);
  for (const char* field : {"packets_sent", "packets_received", "vertices_received", "vertices_inserted"})
    EXPECT_EQ(a.json[field], b.json[field]) << field;
  EXPECT_NE(a.json["packets_received"], c.json["packets_received"]);
}

TEST_F(SimTest, TuneInWaitsAtMostOneSegmentForTheBase) {
  const auto r = sim(kFandisk + " --j 4 --tune-in 0.55 --cycles 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto& j = r.json;
  EXPECT_EQ(j["j"], 4);
  EXPECT_EQ(j["state"], "complete");
  // Tuned in mid-cycle, the next B is at most one segment (1/j of the cycle) away.
  EXPECT_LE(j["cycles_to_base"].get<double>(), 1.0 / 4 + 0.1);
  // And one cycle from there holds every chunk: no second cycle is needed.
  EXPECT_LE(j["cycles_to_complete"].get<double>(), 1.0);
}

// --early in-turn: tuned in late in the cycle (j = 1), the client inserts in stream order, so
// its rebuild is the one of a client that tuned in at the base mesh, flip for flip; with-base
// inserts the cycle's tail first and ends elsewhere.
TEST_F(SimTest, InTurnRebuildsAsIfTunedInAtTheBase) {
  const std::string elephant = std::string(MESHCAST_TEST_DATA) + "/elephant.off --reference " +
                               std::string(MESHCAST_TEST_DATA) + "/elephant.off --cycles 2";
  const auto at_base = sim(elephant);
  const auto in_turn = sim(elephant + " --tune-in 0.7 --early in-turn");
  const auto with_base = sim(elephant + " --tune-in 0.7 --early with-base");
  ASSERT_EQ(at_base.exit_code, 0) << at_base.out;
  ASSERT_EQ(in_turn.exit_code, 0) << in_turn.out;
  ASSERT_EQ(with_base.exit_code, 0) << with_base.out;
  for (const char* field : {"vertices_inserted", "flips", "unfolded", "mesh_faces", "hausdorff", "rms"})
    EXPECT_EQ(in_turn.json[field], at_base.json[field]) << field;
  EXPECT_EQ(in_turn.json["state"], "complete");
  EXPECT_NE(with_base.json["flips"], at_base.json["flips"]);
}

TEST_F(SimTest, StreamFileInputAndMeshOutput) {
  const fs::path dir = fs::temp_directory_path() / ("meshcast-sim-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto load = geometry::read_mesh(kFandisk);
  ASSERT_TRUE(load.ok());
  server::DecomposeOptions options;
  options.model_name = "fandisk";
  const auto stream = server::decompose(load.mesh, options).stream;
  const auto bytes = proto::encode_stream_file(stream);
  const std::string mcs = (dir / "fandisk.mcs").string();
  std::ofstream(mcs, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  const std::string out = (dir / "rebuilt.ply").string();
  const auto r = sim(mcs + " --order random --seed 4 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.json["state"], "complete");
  EXPECT_EQ(r.json["stream_vertices"], stream.vertices.size());
  auto rebuilt = geometry::read_mesh(out);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.error;
  EXPECT_EQ(rebuilt.mesh.n_vertices(), r.json["mesh_vertices"].get<std::size_t>());
  fs::remove_all(dir);
}

// --roi and --max-vertices as meshcast-client takes them: a partial model, offline, with what
// was left out counted.
TEST_F(SimTest, RegionOfInterestAndVertexCapAsTheClient) {
  const auto roi = sim(kFandisk + " --roi sphere:0,0,0,0.5");
  ASSERT_EQ(roi.exit_code, 0) << roi.out;
  const auto& j = roi.json;
  EXPECT_EQ(j["state"], "complete");
  EXPECT_GT(j["outside_roi"].get<int>(), 0);
  EXPECT_GT(j["vertices_inserted"].get<int>(), 0);
  int accounted = 0;  // every stream vertex is inserted or counted where it went
  for (const char* field : {"vertices_inserted", "outside_roi", "outside_box", "coincident", "rejected"})
    accounted += j[field].get<int>();
  EXPECT_EQ(accounted, j["stream_vertices"].get<int>());
  const auto capped = sim(kFandisk + " --max-vertices 1000");
  ASSERT_EQ(capped.exit_code, 0) << capped.out;
  EXPECT_EQ(capped.json["mesh_vertices"], 1000);
  EXPECT_EQ(capped.json["vertices_over_cap"].get<int>(),
            capped.json["base_vertices"].get<int>() + capped.json["stream_vertices"].get<int>() - 1000);
}

// Nothing heard: the JSON has the same fields as ever (0 where there is no mesh), and --out,
// which cannot be written, is exit 1 after it, not a missing report.
TEST_F(SimTest, NoBaseMeshStillReportsEveryField) {
  const std::string out = (fs::temp_directory_path() / ("meshcast-sim-none-" + std::to_string(::getpid()) + ".ply"));
  const auto r = sim(kFandisk + " --loss 1 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  const auto j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["state"], "listening");
  for (const char* field :
       {"mesh_vertices", "mesh_faces", "flips", "outside_roi", "vertices_over_cap", "memory_bytes", "session_bytes"})
    EXPECT_EQ(j[field], 0) << field;
  EXPECT_FALSE(fs::exists(out));
}

// A j past the chunk count is used as the count, and said, as meshcast-server says it.
TEST_F(SimTest, AJTooLargeIsCappedWithAWarning) {
  const std::string err = (fs::temp_directory_path() / ("meshcast-sim-j-" + std::to_string(::getpid()))).string();
  const auto r = sim(kFandisk + " --j 100000");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  ASSERT_EQ(std::system((kSim + " " + kFandisk + " --j 100000 >/dev/null 2>" + err).c_str()), 0);
  std::ifstream in(err);
  const std::string log{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  fs::remove(err);
  const std::string used = std::to_string(r.json["j"].get<int>());
  EXPECT_NE(log.find("warning: j = 100000 is more than the " + used + " chunks; using j = " + used),
            std::string::npos)
      << log;
}

TEST_F(SimTest, BadUsageExitsTwo) {
  EXPECT_EQ(sim("").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --loss 1.5").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --order sideways").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --out x.txt").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --out /nonexistent/rebuilt.ply").exit_code, 2);  // before the run, not after it
  EXPECT_EQ(sim(kFandisk + " --loss nan").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --tune-in nan").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --seed -1").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --vertices -1").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --roi ball:1").exit_code, 2);
  EXPECT_EQ(sim(kFandisk + " --max-vertices 2").exit_code, 2);
  EXPECT_EQ(sim("/nonexistent/model.off").exit_code, 2);
  EXPECT_EQ(sim("--help").exit_code, 0);
}

// The rebuild never replaces the mesh it came from, nor the reference it is measured against
// (it once did, exit 0), however the path is spelt.
TEST_F(SimTest, RefusesAnOutputThatIsTheInputOrTheReference) {
  const fs::path dir = fs::temp_directory_path() / ("meshcast-sim-out-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto input = (dir / "t.off").string(), reference = (dir / "r.off").string();
  fs::copy_file(kFandisk, input);
  fs::copy_file(kFandisk, reference);
  const auto size = fs::file_size(kFandisk);
  EXPECT_EQ(sim(input + " --vertices 100 --out " + (dir / "." / "t.off").string()).exit_code, 2);
  EXPECT_EQ(sim(input + " --vertices 100 --reference " + reference + " --out " + reference).exit_code, 2);
  EXPECT_EQ(fs::file_size(input), size);
  EXPECT_EQ(fs::file_size(reference), size);
  fs::remove_all(dir);
}

TEST(LossModelTest, IndependentLossHitsItsRate) {
  auto loss = LossModel::independent(0.3, 1);
  int lost = 0;
  for (int i = 0; i < 100000; ++i) lost += loss.lose();
  EXPECT_NEAR(lost / 100000.0, 0.3, 0.01);
  auto none = LossModel::independent(0, 1);
  for (int i = 0; i < 1000; ++i) EXPECT_FALSE(none.lose());
}

TEST(LossModelTest, BurstsHaveTheirMeanLengthAndRate) {
  for (double p : {0.1, 0.5}) {
    auto loss = LossModel::bursts(p, 8, 2);
    int lost = 0, bursts = 0;
    bool previous = false;
    for (int i = 0; i < 400000; ++i) {
      const bool l = loss.lose();
      lost += l;
      if (l && !previous) ++bursts;
      previous = l;
    }
    EXPECT_NEAR(lost / 400000.0, p, 0.02) << p;
    EXPECT_NEAR(static_cast<double>(lost) / bursts, 8.0, 0.6) << p;
  }
  // Beyond L/(L+1) the bursts must grow to reach the rate.
  auto heavy = LossModel::bursts(0.95, 4, 3);
  int lost = 0;
  for (int i = 0; i < 100000; ++i) lost += heavy.lose();
  EXPECT_NEAR(lost / 100000.0, 0.95, 0.01);
  EXPECT_THROW(LossModel::bursts(0.5, 0.5, 1), std::invalid_argument);
}

}  // namespace
}  // namespace meshcast::client
