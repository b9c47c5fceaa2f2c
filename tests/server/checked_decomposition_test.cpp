// Guards the server's check on its decomposition: listed vertices stay in the base mesh, and the
// loop stops at the tolerance, when the check names nothing new, or when its rounds are spent,
// returning the closest rebuild. The checks here are scripted; client_tests' LosslessCheck runs
// the real one (a simulated client) on libcgal-demo models.
#include "server/decompose/checked_decomposition.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/mesh_io.hpp"

namespace meshcast::server {
namespace {

geometry::Mesh fandisk() {
  auto loaded = geometry::read_mesh(std::string(MESHCAST_TEST_DATA) + "/fandisk.off");
  EXPECT_TRUE(loaded.ok()) << loaded.error;
  return std::move(loaded.mesh);
}

bool in_base(const proto::Stream& s, const proto::QuantizedPoint& q) {
  return std::find(s.base.positions.begin(), s.base.positions.end(), q) != s.base.positions.end();
}

// A check that reports the given Hausdorff distances in turn and names `per_round` stream
// vertices of each stream it sees (the last ones: the first the decimater removed).
struct Scripted {
  explicit Scripted(std::vector<double> h, std::size_t n = 10) : hausdorff(std::move(h)), per_round(n) {}
  std::vector<double> hausdorff;
  std::size_t per_round;
  std::vector<proto::Stream> seen;
  LosslessCheck check() {
    return [this](const proto::Stream& stream, const geometry::Mesh&, double, const std::atomic<bool>*) {
      geometry::LosslessVerdict v;
      v.distance.hausdorff = hausdorff.at(seen.size());
      for (std::size_t i = 0; i < per_round && i < stream.vertices.size(); ++i)
        v.keep.push_back(stream.vertices[stream.vertices.size() - 1 - i].position);
      seen.push_back(stream);
      return v;
    };
  }
};

TEST(CheckedDecomposition, ListedVerticesStayInTheBaseMesh) {
  const auto mesh = fandisk();
  const auto plain = decompose(mesh, {});
  DecomposeOptions options;
  for (std::size_t i = 0; i < 40; ++i) options.keep.push_back(plain.stream.vertices[i * 100].position);
  options.keep.push_back({1, 2, 3});  // no vertex there: ignored
  const auto kept = decompose(mesh, options);
  EXPECT_EQ(kept.summary.kept_vertices, 40u);
  for (std::size_t i = 0; i + 1 < options.keep.size(); ++i) EXPECT_TRUE(in_base(kept.stream, options.keep[i])) << i;
  EXPECT_EQ(kept.summary.input_vertices, kept.summary.base_vertices + kept.summary.stream_vertices);
  // The decimater still reaches its face count: it removes other vertices instead.
  EXPECT_EQ(kept.summary.base_faces, plain.summary.base_faces);
  for (const auto& v : kept.stream.vertices)
    EXPECT_EQ(std::find(options.keep.begin(), options.keep.end(), v.position), options.keep.end());
}

TEST(CheckedDecomposition, NoToleranceMeansNoCheck) {
  Scripted script({0.5});
  const auto d = decompose_checked(fandisk(), {}, script.check(), {0, 8});
  EXPECT_TRUE(script.seen.empty());
  EXPECT_EQ(d.summary.decompositions, 1);
  EXPECT_FALSE(d.summary.lossless_hausdorff);
}

TEST(CheckedDecomposition, StopsOnceWithinTheTolerance) {
  Scripted script({0.03, 0.02, 0.004, 0.001});
  const auto d = decompose_checked(fandisk(), {}, script.check(), {0.005, 8});
  ASSERT_EQ(script.seen.size(), 3u);
  EXPECT_EQ(d.summary.decompositions, 3);
  EXPECT_DOUBLE_EQ(*d.summary.lossless_hausdorff, 0.004);
  EXPECT_EQ(d.stream, script.seen[2]);
  EXPECT_EQ(d.summary.kept_vertices, 20u);  // what the first two checks named
  // Each round keeps what the rounds before it named.
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_TRUE(in_base(script.seen[1], script.seen[0].vertices[script.seen[0].vertices.size() - 1 - i].position));
    EXPECT_TRUE(in_base(script.seen[2], script.seen[0].vertices[script.seen[0].vertices.size() - 1 - i].position));
  }
}

TEST(CheckedDecomposition, ReturnsTheClosestRebuildWhenTheRoundsAreSpent) {
  Scripted script({0.03, 0.01, 0.02});
  const auto d = decompose_checked(fandisk(), {}, script.check(), {0.005, 2});
  ASSERT_EQ(script.seen.size(), 3u);
  EXPECT_EQ(d.summary.decompositions, 3);
  EXPECT_DOUBLE_EQ(*d.summary.lossless_hausdorff, 0.01);
  EXPECT_EQ(d.stream, script.seen[1]);
}

TEST(CheckedDecomposition, StopsWhenTheCheckNamesNothingNew) {
  Scripted script({0.03, 0.02, 0.01}, 0);
  const auto d = decompose_checked(fandisk(), {}, script.check(), {0.005, 8});
  EXPECT_EQ(script.seen.size(), 1u);
  EXPECT_EQ(d.summary.decompositions, 1);
  EXPECT_EQ(d.summary.kept_vertices, 0u);
}

}  // namespace
}  // namespace meshcast::server
