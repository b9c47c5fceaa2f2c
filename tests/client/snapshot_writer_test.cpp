// Guards snapshot and status files: complete files under numbered and latest names, safe names, atomic rewrites.
#include "client/snapshot_writer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "client/status_writer.hpp"
#include "common/mesh_io.hpp"
#include "common/version.hpp"
#include "tests/temp_dir.hpp"

namespace meshcast::client {
namespace {

namespace fs = std::filesystem;

geometry::Mesh tetrahedron() {
  geometry::Mesh mesh;
  auto a = mesh.add_vertex({0, 0, 0});
  auto b = mesh.add_vertex({1, 0, 0});
  auto c = mesh.add_vertex({0, 1, 0});
  auto d = mesh.add_vertex({0, 0, 1});
  mesh.add_face(a, c, b);
  mesh.add_face(a, b, d);
  mesh.add_face(b, c, d);
  mesh.add_face(c, a, d);
  return mesh;
}

class SnapshotWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = meshcast::testing::test_temp_dir("meshcast-snapshot-");
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

TEST_F(SnapshotWriterTest, NumberedAndLatestAreCompleteMeshes) {
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::ply);
  std::string error;
  auto first = writer.write(tetrahedron(), "fandisk", &error);
  ASSERT_TRUE(first) << error;
  EXPECT_EQ(fs::path(first->path).filename(), "fandisk-000001.ply");
  auto mesh = tetrahedron();
  mesh.split(mesh.face_handle(0), geometry::Point(0.2, 0.2, 0));
  auto second = writer.write(mesh, "fandisk", &error);
  ASSERT_TRUE(second) << error;
  EXPECT_EQ(fs::path(second->path).filename(), "fandisk-000002.ply");
  EXPECT_EQ(names(), (std::vector<std::string>{"fandisk-000001.ply", "fandisk-000002.ply", "fandisk-latest.ply"}));
  auto latest = geometry::read_mesh(writer.latest_path("fandisk"));
  ASSERT_TRUE(latest.ok()) << latest.error;
  EXPECT_EQ(latest.mesh.n_vertices(), 5u);
  EXPECT_EQ(latest.mesh.n_faces(), 6u);
  auto old = geometry::read_mesh(first->path);
  ASSERT_TRUE(old.ok()) << old.error;
  EXPECT_EQ(old.mesh.n_vertices(), 4u);
  EXPECT_EQ(writer.written(), 2u);
}

TEST_F(SnapshotWriterTest, EveryFormatReadsBack) {
  for (auto format : {geometry::MeshFormat::ply, geometry::MeshFormat::obj, geometry::MeshFormat::off,
                      geometry::MeshFormat::stl}) {
    SnapshotWriter writer(dir_.string(), format);
    std::string error;
    auto path = writer.write(tetrahedron(), "tet", &error);
    ASSERT_TRUE(path) << error;
    EXPECT_EQ(fs::path(path->path).extension(), std::string(".") + geometry::extension(format));
    auto back = geometry::read_mesh(path->path);
    ASSERT_TRUE(back.ok()) << back.error;
    EXPECT_EQ(back.mesh.n_faces(), 4u);
  }
}

TEST_F(SnapshotWriterTest, NumberingContinuesAfterAnEarlierRun) {
  std::string error;
  {
    SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off);
    ASSERT_TRUE(writer.write(tetrahedron(), "m", &error));
    ASSERT_TRUE(writer.write(tetrahedron(), "m", &error));
    ASSERT_TRUE(writer.write(tetrahedron(), "other", &error));
  }
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off);
  auto path = writer.write(tetrahedron(), "m", &error);
  ASSERT_TRUE(path) << error;
  EXPECT_EQ(fs::path(path->path).filename(), "m-000003.off");
  auto other = writer.write(tetrahedron(), "other", &error);
  EXPECT_EQ(fs::path(other->path).filename(), "other-000002.off");
}

// --keep: the newest numbered files per model stay, an earlier run's counted in; the latest
// name, other models and other formats are not touched.
TEST_F(SnapshotWriterTest, KeepsTheNewestNumberedFilesOfAModel) {
  std::string error;
  {
    SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off);  // keep 0: all
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.write(tetrahedron(), "m", &error)) << error;
    ASSERT_TRUE(writer.write(tetrahedron(), "other", &error)) << error;
    EXPECT_EQ(writer.removed(), 0u);
  }
  SnapshotWriter ply(dir_.string(), geometry::MeshFormat::ply, 1);
  ASSERT_TRUE(ply.write(tetrahedron(), "m", &error)) << error;
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off, 2);
  ASSERT_TRUE(writer.write(tetrahedron(), "m", &error)) << error;
  EXPECT_EQ(writer.removed(), 2u);
  EXPECT_EQ(names(), (std::vector<std::string>{"m-000001.ply", "m-000003.off", "m-000004.off", "m-latest.off",
                                               "m-latest.ply", "other-000001.off", "other-latest.off"}));
  ASSERT_TRUE(writer.write(tetrahedron(), "m", &error)) << error;
  EXPECT_EQ(writer.removed(), 3u);
  EXPECT_TRUE(fs::exists(dir_ / "m-000004.off"));
  EXPECT_TRUE(fs::exists(dir_ / "m-000005.off"));
  EXPECT_FALSE(fs::exists(dir_ / "m-000003.off"));
  auto latest = geometry::read_mesh(writer.latest_path("m"));
  ASSERT_TRUE(latest.ok()) << latest.error;
}

// Only the names the writer gives count as an earlier run's: a user's "m-2.off" or "m-99.off"
// took places under --keep that it never freed, and an absurd number wrapped the next one
// round to "m-000000.off", then over an earlier run's "m-000001.off".
TEST_F(SnapshotWriterTest, NumbersOnlyItsOwnNames) {
  fs::create_directories(dir_);
  for (const char* name : {"m-000001.off", "m-2.off", "m-99.off", "m-18446744073709551615.off", "m-0000003.off"})
    std::ofstream(dir_ / name) << "x";
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off, 2);
  std::string error;
  for (const char* expected : {"m-000002.off", "m-000003.off"}) {
    const auto written = writer.write(tetrahedron(), "m", &error);
    ASSERT_TRUE(written) << error;
    EXPECT_EQ(fs::path(written->path).filename(), expected);
  }
  EXPECT_EQ(writer.removed(), 1u);
  EXPECT_EQ(names(), (std::vector<std::string>{"m-0000003.off", "m-000002.off", "m-000003.off",
                                               "m-18446744073709551615.off", "m-2.off", "m-99.off", "m-latest.off"}));
}

// A folder in the way of the latest name: the numbered file is written and counted all the
// same, and the latest name's failure is said apart (it was once the snapshot's failure: the
// same state then went to a new numbered file at every attempt, and none was counted).
TEST_F(SnapshotWriterTest, ALatestNameInTheWayLeavesTheNumberedFileWritten) {
  fs::create_directories(dir_ / "m-latest.off" / "sub");
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::off);
  std::string error;
  const auto written = writer.write(tetrahedron(), "m", &error);
  ASSERT_TRUE(written) << error;
  EXPECT_EQ(fs::path(written->path).filename(), "m-000001.off");
  EXPECT_NE(written->latest_error.find("m-latest.off"), std::string::npos) << written->latest_error;
  EXPECT_EQ(writer.written(), 1u);
  EXPECT_TRUE(geometry::read_mesh(written->path).ok());
  EXPECT_EQ(names(), (std::vector<std::string>{"m-000001.off", "m-latest.off"}));  // no temporary left
  fs::remove_all(dir_ / "m-latest.off");
  const auto next = writer.write(tetrahedron(), "m", &error);
  ASSERT_TRUE(next) << error;
  EXPECT_EQ(next->latest_error, "");
  EXPECT_TRUE(geometry::read_mesh(writer.latest_path("m")).ok());
}

TEST_F(SnapshotWriterTest, ModelNamesFromTheNetworkCannotLeaveTheDirectory) {
  EXPECT_EQ(safe_model_name("../../etc/passwd"), "_.._etc_passwd");
  EXPECT_EQ(safe_model_name(""), "model");
  EXPECT_EQ(safe_model_name("..."), "model");
  EXPECT_EQ(safe_model_name("bunny 00"), "bunny_00");
  EXPECT_EQ(safe_model_name(std::string(200, 'a')).size(), 64u);
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::ply);
  std::string error;
  auto path = writer.write(tetrahedron(), "../escape", &error);
  ASSERT_TRUE(path) << error;
  EXPECT_EQ(fs::path(path->path).parent_path(), dir_);
}

TEST_F(SnapshotWriterTest, NoTemporaryFilesAreLeftAndFailureIsReported) {
  SnapshotWriter writer(dir_.string(), geometry::MeshFormat::ply);
  std::string error;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(writer.write(tetrahedron(), "t", &error)) << error;
  for (const auto& name : names()) EXPECT_NE(name.front(), '.') << name;
  // A directory that cannot be made: a plain file is in the way.
  fs::create_directories(dir_);
  std::ofstream(dir_ / "blocked") << "x";
  SnapshotWriter blocked((dir_ / "blocked" / "sub").string(), geometry::MeshFormat::ply);
  error.clear();
  EXPECT_FALSE(blocked.write(tetrahedron(), "t", &error));
  EXPECT_FALSE(error.empty());
}

TEST_F(SnapshotWriterTest, StatusJsonAndMetricsCarryTheDesignFields) {
  fs::create_directories(dir_);
  StatusReport r;
  r.session = "00000000deadbeef";
  r.model = "fan\"disk";
  r.state = "building";
  r.vertices_inserted = 10;
  r.vertices_total = 20;
  r.packets_received = 7;
  r.packets_invalid = 2;
  r.queue_drops = 1;
  r.seconds_to_first_packet = 0.5;
  r.seconds_to_base = 1.25;
  r.started_at = 1700000000.0;
  r.updated_at = 1700000001.5;
  r.last_packet_at = 1700000001.25;
  r.vertices_over_cap = 3;
  r.memory_bytes = 1 << 20;
  r.session_bytes = 4096;
  r.snapshots_failed = 5;
  const std::string status = (dir_ / "status.json").string();
  const std::string metrics = (dir_ / "client.prom").string();
  StatusWriter writer(status, metrics);
  std::string error;
  ASSERT_TRUE(writer.write(r, &error)) << error;
  std::ifstream in(status);
  const auto j = nlohmann::json::parse(in);
  for (const char* field : {"session", "state", "vertices_inserted", "vertices_total", "packets_received",
                            "packets_duplicate", "packets_invalid", "packets_lost_estimate", "seconds_to_first_packet",
                            "seconds_to_base", "seconds_to_complete", "queue_drops", "started_at", "updated_at", "last_packet_at",
                            "vertices_over_cap", "memory_bytes", "session_bytes"})
    EXPECT_TRUE(j.contains(field)) << field;
  EXPECT_EQ(j["state"], "building");
  EXPECT_EQ(j["vertices_total"], 20);
  EXPECT_DOUBLE_EQ(j["seconds_to_base"].get<double>(), 1.25);
  EXPECT_TRUE(j["seconds_to_complete"].is_null());
  EXPECT_EQ(j["started_at"], "2023-11-14T22:13:20.000Z");
  EXPECT_EQ(j["last_packet_at"], "2023-11-14T22:13:21.250Z");
  EXPECT_EQ(j["vertices_over_cap"], 3);
  EXPECT_EQ(j["session_bytes"], 4096);
  EXPECT_EQ(j["snapshots_failed"], 5);
  EXPECT_EQ(j["version"], common::release());
  std::ifstream prom(metrics);
  std::stringstream text;
  text << prom.rdbuf();
  EXPECT_NE(text.str().find("meshcast_client_packets_invalid_total 2\n"), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_snapshots_failed_total 5\n"), std::string::npos);
  EXPECT_NE(text.str().find("model=\"fan\\\"disk\""), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_state{state=\"building\"} 1\n"), std::string::npos);
  EXPECT_EQ(text.str().find("seconds_to_complete"), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_last_packet_timestamp_seconds 1700000001.25\n"),
            std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_vertices_over_cap 3\n"), std::string::npos);
  EXPECT_NE(text.str().find("# HELP meshcast_client_session_bytes Bytes the session holds: "), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_session_bytes 4096\n"), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_memory_bytes 1048576\n"), std::string::npos);
  EXPECT_NE(text.str().find("meshcast_client_build_info{version=\"" + std::string(common::release()) +
                            "\",protocol=\"1\"} 1\n"),
            std::string::npos)
      << text.str();
}

}  // namespace
}  // namespace meshcast::client
