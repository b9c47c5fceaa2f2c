// Guards the simulated lossless rebuild that the server checks its decomposition with, on
// libcgal-demo models: it finds bull's bridged gaps and names input vertices around them, and
// with those kept in the base mesh the rebuild comes within the tolerance. meshcast-sim's
// tests (sim_test) measure the same through the whole broadcast path.
#include "client/lossless_check.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <string>

#include "common/mesh_io.hpp"
#include "proto/quantizer.hpp"
#include "server/decompose/checked_decomposition.hpp"

namespace meshcast::client {
namespace {

geometry::Mesh load(const std::string& name) {
  auto loaded = geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/" + name);
  EXPECT_TRUE(loaded.ok()) << loaded.error;
  return std::move(loaded.mesh);
}

TEST(LosslessCheck, FindsNothingToKeepWhereTheRebuildIsClose) {
  const auto mesh = load("fandisk.off");
  const auto stream = server::decompose(mesh, {}).stream;
  const auto verdict = check_lossless(stream, mesh, 0.005);
  EXPECT_LE(verdict.distance.hausdorff, 0.005);
  EXPECT_GT(verdict.distance.samples, 0u);
  EXPECT_TRUE(verdict.keep.empty());
}

TEST(LosslessCheck, NamesInputVerticesAroundBullsBridgedGaps) {
  const auto mesh = load("bull.off");
  const auto stream = server::decompose(mesh, {}).stream;
  const auto verdict = check_lossless(stream, mesh, 0.005);
  // The base mesh bridges the gap under the horns, and the stream's points refine the bridge.
  EXPECT_GT(verdict.distance.hausdorff, 0.02);
  ASSERT_FALSE(verdict.keep.empty());
  const proto::Quantizer quantizer(stream.box, stream.quant_bits);
  std::vector<proto::QuantizedPoint> input;
  for (auto v : mesh.vertices())
    input.push_back(quantizer.quantize({mesh.point(v)[0], mesh.point(v)[1], mesh.point(v)[2]}));
  for (const auto& q : verdict.keep) EXPECT_NE(std::find(input.begin(), input.end(), q), input.end());
}

TEST(LosslessCheck, KeepingThoseVerticesBringsBullWithinTheTolerance) {
  const auto mesh = load("bull.off");
  const auto plain = server::decompose(mesh, {});
  const auto checked = server::decompose_checked(mesh, {}, check_lossless, {});
  ASSERT_TRUE(checked.summary.lossless_hausdorff);
  EXPECT_GT(checked.summary.decompositions, 1);
  EXPECT_GT(checked.summary.kept_vertices, 0u);
  EXPECT_LE(*checked.summary.lossless_hausdorff, 0.01);
  // Measured again, independently of the loop's own figure.
  EXPECT_LE(check_lossless(checked.stream, mesh, 0.005).distance.hausdorff, 0.01);
  // Smaller than the uniformly finer base mesh it stands for (4,000 faces: bull 0.61%).
  EXPECT_GT(checked.summary.base_faces, plain.summary.base_faces);
  EXPECT_LT(checked.summary.base_faces, 4000u);
}

// A daemon asked to stop does not wait for the rest of the check (minutes for 1M vertices).
TEST(LosslessCheck, StopsWhenAsked) {
  const auto mesh = load("bull.off");
  std::atomic<bool> stop{true};
  EXPECT_TRUE(check_lossless(server::decompose(mesh, {}).stream, mesh, 0.005, &stop).stopped);
  server::DecomposeOptions options;
  int checks = 0;
  // Stopped during the first check: decompose itself saw no stop yet.
  auto stopping = [&](const proto::Stream& s, const geometry::Mesh& m, double t, const std::atomic<bool>*) {
    ++checks;
    return check_lossless(s, m, t, &stop);
  };
  EXPECT_THROW(server::decompose_checked(mesh, options, stopping, {}), server::DecomposeStopped);
  EXPECT_EQ(checks, 1);
}

}  // namespace
}  // namespace meshcast::client
