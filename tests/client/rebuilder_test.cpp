// Guards the Rebuilder: an ANNOUNCE's vertex count never sizes the engine past the cap, the
// base mesh is handed out before the engine is set up, and vertex packets go in by batches
// that stay small beside the mesh and the stream, with nothing left waiting by flush().
#include <gtest/gtest.h>

#include "client/rebuilder.hpp"

namespace meshcast::client {
namespace {

proto::BaseMesh tetrahedron() {
  proto::BaseMesh b;
  b.positions = {{0, 0, 0}, {65535, 0, 0}, {0, 65535, 0}, {0, 0, 65535}};
  b.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  b.feature_vertex.assign(4, false);
  return b;
}

proto::Announce announce_of(std::uint32_t stream_vertices) {
  proto::Announce a;
  a.model_name = "tetra";
  a.box = {{0, 0, 0}, {1, 1, 1}};
  a.base_vertices = 4;
  a.base_faces = 4;
  a.stream_vertices = stream_vertices;
  return a;
}

std::size_t vertex_cap_after_base(Rebuilder& rebuilder, const proto::Announce& announce) {
  Event event;
  event.verdict = Verdict::accepted;
  event.base = tetrahedron();
  EXPECT_TRUE(rebuilder.apply(std::move(event), &announce).base_ready);
  return rebuilder.engine()->vertex_cap();
}

TEST(RebuilderTest, AForgedHugeVertexCountIsCappedBeforeTheEngineIsSized) {
  Rebuilder rebuilder(std::nullopt, 1000);
  // 2^28 announced vertices would reserve tens of GB; the cap keeps the engine at 2 × 1000 + 64.
  EXPECT_EQ(vertex_cap_after_base(rebuilder, announce_of(1u << 28)), 2 * 1000 + 64);
}

TEST(RebuilderTest, AModelBelowTheCapIsSizedByItsAnnouncement) {
  Rebuilder rebuilder(std::nullopt, 1000);
  EXPECT_EQ(vertex_cap_after_base(rebuilder, announce_of(96)), 2 * 100 + 64);
}

TEST(RebuilderTest, TheDefaultCapBoundsTheLargestAnnouncement) {
  Rebuilder rebuilder;
  EXPECT_EQ(vertex_cap_after_base(rebuilder, announce_of(1u << 28)), 2 * Rebuilder::kDefaultMaxVertices + 64);
}

// Setting the engine up takes 0.12 s for 1.66M expected vertices; the first snapshot, written
// from on_base, must not wait for it.
TEST(RebuilderTest, OnBaseGetsTheBareBaseMeshBeforeTheEngineIsSetUp) {
  Rebuilder rebuilder;
  Event event;
  event.verdict = Verdict::accepted;
  event.base = tetrahedron();
  const auto announce = announce_of(96);
  bool called = false;
  const auto applied = rebuilder.apply(std::move(event), &announce, [&](const geometry::Mesh& base) {
    called = true;
    EXPECT_FALSE(rebuilder.has_mesh()) << "the engine was set up first";
    EXPECT_EQ(base.n_vertices(), 4u);
    EXPECT_EQ(base.n_faces(), 4u);
    EXPECT_EQ(rebuilder.model_name(), "tetra");
  });
  EXPECT_TRUE(called);
  EXPECT_TRUE(applied.base_ready);
  ASSERT_TRUE(rebuilder.has_mesh());
  EXPECT_EQ(rebuilder.mesh().n_faces(), 4u);
}

TEST(RebuilderTest, ABatchIsAtMostA16thOfTheMeshAndA512thOfTheStream) {
  EXPECT_EQ(Rebuilder::batch_vertices(1646031, 11059), 11059u / 16);  // fandisk Loop⁴ at its base
  EXPECT_EQ(Rebuilder::batch_vertices(1646031, 1000000), 1646031u / 512);
  EXPECT_EQ(Rebuilder::batch_vertices(8000000, 8000000), Rebuilder::kMaxBatchVertices);
  EXPECT_EQ(Rebuilder::batch_vertices(2800, 100000), 5u);  // a small model: packet by packet
  EXPECT_EQ(Rebuilder::batch_vertices(1u << 28, 4), 0u);    // a forged count changes nothing
}

// A flat 41 × 41 grid in the box's middle plane: 1681 vertices, so batches of up to 105.
proto::BaseMesh flat_grid() {
  constexpr int n = 41;
  proto::BaseMesh b;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) b.positions.push_back({std::uint32_t(x * 1600), std::uint32_t(y * 1600), 32768});
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const std::uint32_t v = y * n + x;
      b.faces.push_back({v, v + 1, v + n + 1});
      b.faces.push_back({v, v + n + 1, v + n});
    }
  b.feature_vertex.assign(b.positions.size(), false);
  return b;
}

// 30 points inside the grid's cells (none on a grid vertex), different for each `seed`.
proto::VertexPacket packet_of(std::uint32_t seed) {
  proto::VertexPacket packet;
  packet.packet_index = seed;
  for (std::uint32_t i = 0; i < 30; ++i) {
    const std::uint32_t cell = (seed * 30 + i) % 1600;
    packet.vertices.push_back({{cell % 40 * 1600 + 400 + seed % 7 * 100, cell / 40 * 1600 + 900, 32768}, false});
  }
  return packet;
}

TEST(RebuilderTest, VertexPacketsGoInByBatchesAndFlushLeavesNothingWaiting) {
  Rebuilder rebuilder;
  auto announce = announce_of(512 * 100);  // batches of min(100, 1681 / 16) = 100 vertices
  announce.base_vertices = 41 * 41;
  Event base;
  base.verdict = Verdict::accepted;
  base.base = flat_grid();
  ASSERT_TRUE(rebuilder.apply(std::move(base), &announce).base_ready);
  const auto apply_packet = [&](std::uint32_t seed, bool complete = false) {
    Event event;
    event.verdict = Verdict::accepted;
    event.vertices.push_back(packet_of(seed));
    event.complete = complete;
    return rebuilder.apply(std::move(event), &announce);
  };
  for (std::uint32_t k = 0; k < 3; ++k) EXPECT_EQ(apply_packet(k).vertices, 0u) << "packet " << k;
  EXPECT_EQ(rebuilder.vertices_applied(), 0u);
  EXPECT_EQ(rebuilder.mesh().n_vertices(), 41u * 41);
  // The fourth packet fills the batch (120 >= 100): all four go in.
  EXPECT_EQ(apply_packet(3).vertices, 120u);
  EXPECT_EQ(rebuilder.engine()->stats().inserted, 120u);
  EXPECT_EQ(apply_packet(4).vertices, 0u);
  EXPECT_EQ(rebuilder.flush(), 30u);
  EXPECT_EQ(rebuilder.flush(), 0u);
  EXPECT_EQ(rebuilder.vertices_applied(), 150u);
  // The packet that completes the model never waits.
  const auto last = apply_packet(5, true);
  EXPECT_TRUE(last.complete);
  EXPECT_EQ(last.vertices, 30u);
  EXPECT_EQ(rebuilder.engine()->stats().inserted, 180u);
  EXPECT_EQ(rebuilder.mesh().n_vertices(), 41u * 41 + 180);
}

}  // namespace
}  // namespace meshcast::client
