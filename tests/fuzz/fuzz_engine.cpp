// libFuzzer target: the rebuild engine fed arbitrary vertex batches on an arbitrary base mesh.
// Input: [base u8][params u8][expected u16 LE][base bytes, when base mode 2][batches], where a
// batch is [count u8][count × point] and a point is [flags u8][x y z]: u16 quantized over the
// box, or raw doubles when flags bit 1 is set (NaN, ±inf, huge). Checked: no crash, the
// vertex cap holds, the mesh stays consistent (OpenMesh's checker) and every point finite.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

#include <OpenMesh/Tools/Utils/MeshCheckerT.hh>

#include "client/rebuild_engine.hpp"
#include "common/base_mesh.hpp"
#include "proto/quantizer.hpp"
#include "tests/support/grid_base.hpp"

using namespace meshcast;

namespace {

constexpr int kBits = 16;
const proto::Box kBox{{0, 0, 0}, {1, 1, 1}};

void check(bool ok) {
  if (!ok) std::abort();
}

// Reads the input front to back; past the end every read yields zero.
struct Reader {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t at = 0;
  bool done() const { return at >= size; }
  std::uint8_t u8() { return at < size ? data[at++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  double f64() {
    std::uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits |= std::uint64_t{u8()} << (8 * i);
    double d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
};

// A flat side × side grid patch with a boundary of feature edges, or a closed octahedron.
proto::BaseMesh grid_base(std::uint32_t side) {
  proto::BaseMesh b = meshcast::testing::grid_base(side, 32768);
  for (std::uint32_t y = 0; y < side; ++y)
    for (std::uint32_t x = 0; x < side; ++x)
      b.feature_vertex[y * side + x] = x == 0 || y == 0 || x + 1 == side || y + 1 == side;
  for (std::uint32_t i = 0; i + 1 < side; ++i) {
    b.feature_edges.push_back({i, i + 1});
    b.feature_edges.push_back({i * side, (i + 1) * side});
  }
  return b;
}

proto::BaseMesh octahedron() {
  proto::BaseMesh b;
  b.positions = {{65535, 32768, 32768}, {0, 32768, 32768}, {32768, 65535, 32768},
                 {32768, 0, 32768},     {32768, 32768, 65535}, {32768, 32768, 0}};
  b.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  b.feature_vertex.assign(6, false);
  return b;
}

// Arbitrary positions, faces and feature edges: to_mesh must drop what is not manifold.
proto::BaseMesh arbitrary_base(Reader& in) {
  proto::BaseMesh b;
  const std::uint32_t vertices = 3 + in.u8() % 30, faces = 1 + in.u8() % 60, features = in.u8() % 16;
  for (std::uint32_t i = 0; i < vertices; ++i) {
    b.positions.push_back({in.u16(), in.u16(), in.u16()});
    b.feature_vertex.push_back(in.u8() & 1);
  }
  for (std::uint32_t i = 0; i < faces; ++i)
    b.faces.push_back({in.u8() % vertices, in.u8() % vertices, in.u8() % vertices});
  for (std::uint32_t i = 0; i < features; ++i) b.feature_edges.push_back({in.u8() % vertices, in.u8() % vertices});
  return b;
}

proto::FlipParams params(std::uint8_t choice) {
  proto::FlipParams p;
  switch (choice % 4) {
    case 1: p = {0.5f, 1.0f, 10.0f, 90.0f, 1000}; break;   // flip nearly everything, long chains
    case 2: p = {0.0f, 180.0f, 360.0f, 0.0f, 0}; break;    // never flip
    case 3: p = {1.0f, 0.0f, 0.0f, 180.0f, 3}; break;      // every rule fires, tiny budget
    default: break;                                         // the announced defaults
  }
  return p;
}

bool consistent(const geometry::Mesh& mesh) {
  std::ostringstream sink;
  if (!OpenMesh::Utils::MeshCheckerT<geometry::Mesh>(mesh).check(
          OpenMesh::Utils::MeshCheckerT<geometry::Mesh>::CHECK_ALL, sink))
    return false;
  for (const auto v : mesh.vertices())
    for (int axis = 0; axis < 3; ++axis)
      if (!std::isfinite(mesh.point(v)[axis])) return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  const std::uint8_t mode = in.u8();
  const auto flip = params(in.u8());
  const std::size_t expected = in.u16() % 1024;  // the grid is sized by it: keep runs fast
  const proto::BaseMesh base = mode % 3 == 0   ? grid_base(3 + mode / 3 % 8)
                               : mode % 3 == 1 ? octahedron()
                                               : arbitrary_base(in);
  const proto::Quantizer quantizer(kBox, kBits);
  client::RebuildEngine engine(geometry::to_mesh(base, quantizer), kBox, flip, expected);

  std::vector<client::StreamPoint> batch;
  while (!in.done()) {
    batch.clear();
    for (std::uint8_t count = in.u8(); count > 0 && !in.done(); --count) {
      const std::uint8_t flags = in.u8();
      client::StreamPoint p;
      p.feature = flags & 1;
      if (flags & 2) {
        p.position = {in.f64(), in.f64(), in.f64()};
      } else {
        const auto q = quantizer.dequantize({in.u16(), in.u16(), in.u16()});
        p.position = {q[0], q[1], q[2]};
      }
      batch.push_back(p);
    }
    engine.insert_batch(batch);
    check(engine.mesh().n_vertices() <= engine.vertex_cap());
  }
  check(consistent(engine.mesh()));
  return 0;
}
