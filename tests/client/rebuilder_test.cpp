// Guards the Rebuilder: an ANNOUNCE's vertex count never sizes the engine past the cap, the
// base mesh is handed out before the engine is set up, and an old session's last vertices go
// into the old model.
#include <gtest/gtest.h>

#include "client/event_slices.hpp"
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

// Points inside the tetrahedron's face z = 0, one per packet vertex.
proto::VertexPacket points_on_the_floor(int n, int first) {
  proto::VertexPacket p;
  for (int i = 0; i < n; ++i)
    p.vertices.push_back({{static_cast<std::uint32_t>(1000 + 97 * (first + i)), 3000, 0}, false});
  return p;
}

// --max-vertices: the mesh never holds more, whatever the announcement, and the rest are
// counted; the engine's own cap (twice the expected count) would have let them in.
TEST(RebuilderTest, TheMeshStopsAtMaxVerticesAndTheRestAreCounted) {
  Rebuilder rebuilder(std::nullopt, 10);
  vertex_cap_after_base(rebuilder, announce_of(96));
  Event event;
  event.verdict = Verdict::accepted;
  event.vertices = {points_on_the_floor(4, 0), points_on_the_floor(4, 4)};
  EXPECT_EQ(rebuilder.apply(std::move(event), nullptr).vertices, 6u);
  EXPECT_EQ(rebuilder.mesh().n_vertices(), 10u);
  EXPECT_EQ(rebuilder.over_cap(), 2u);
  Event more;
  more.verdict = Verdict::accepted;
  more.vertices = {points_on_the_floor(3, 8)};
  EXPECT_EQ(rebuilder.apply(std::move(more), nullptr).vertices, 0u);
  EXPECT_EQ(rebuilder.mesh().n_vertices(), 10u);
  EXPECT_EQ(rebuilder.over_cap(), 5u);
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

// Two points inside the tetrahedron's faces z = 0 and x = 0.
proto::VertexPacket two_points() {
  proto::VertexPacket p;
  p.vertices = {{{20000, 20000, 0}, false}, {{0, 20000, 20000}, false}};
  return p;
}

Event session_change_with_old_vertices() {
  Event change;
  change.verdict = Verdict::accepted;
  change.session_changed = true;
  change.old_vertices = {two_points()};
  return change;
}

TEST(RebuilderTest, ASessionChangePutsTheOldVerticesIntoTheOldModelBeforeStartingOver) {
  Rebuilder rebuilder;
  vertex_cap_after_base(rebuilder, announce_of(96));
  const auto applied = rebuilder.apply(session_change_with_old_vertices(), nullptr);
  EXPECT_EQ(applied.old_vertices, 2u);
  EXPECT_EQ(applied.vertices, 0u);
  EXPECT_FALSE(rebuilder.has_mesh());
}

// The client daemon applies an event in slices and snapshots the old model at the session
// change: by then the old vertices are in it.
TEST(RebuilderTest, SlicedTheOldVerticesAreInTheOldModelAtTheSessionChange) {
  Rebuilder rebuilder;
  vertex_cap_after_base(rebuilder, announce_of(96));
  auto slices = slice_event(session_change_with_old_vertices(), 16);
  ASSERT_EQ(slices.size(), 2u);
  ASSERT_TRUE(slices[1].session_changed);
  rebuilder.apply(std::move(slices[0]), nullptr);
  ASSERT_TRUE(rebuilder.has_mesh());
  EXPECT_EQ(rebuilder.vertices_applied(), 2u);
  EXPECT_EQ(rebuilder.mesh().n_vertices(), 6u);
  rebuilder.apply(std::move(slices[1]), nullptr);
  EXPECT_FALSE(rebuilder.has_mesh());
}

}  // namespace
}  // namespace meshcast::client
