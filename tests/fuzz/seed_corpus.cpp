// Writes the fuzzers' seed corpora from real encodings: seed-corpus DIR makes
// DIR/packet/* (datagrams of every type), DIR/stream_file/* (.mcs files), DIR/engine/*
// (vertex batches on each kind of base mesh, in fuzz_engine's input layout),
// DIR/signed_session/* (records naming fuzz_signed_session's genuine datagrams) and
// DIR/mesh_file/* (small files of each mesh format, after fuzz_mesh_file's format byte).
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "../proto/test_streams.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/stream_file.hpp"

using namespace meshcast::proto;
namespace fs = std::filesystem;

namespace {
void write(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}
// fuzz_mesh_file input: the format byte (0 OFF, 1 PLY, 2 OBJ, 3 STL), then the file.
std::vector<std::uint8_t> mesh_seed(std::uint8_t format, const std::string& text) {
  std::vector<std::uint8_t> out(text.size() + 1, format);
  std::copy(text.begin(), text.end(), out.begin() + 1);
  return out;
}

template <typename T>
void append_le(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // the machines this runs on are little-endian
  out.append(bytes, sizeof(T));
}

// A square of two triangles in binary PLY and binary STL.
std::string binary_ply() {
  std::string out =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  for (float c : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f}) append_le(out, c);
  for (const auto& face : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{1, 3, 2}}) {
    out.push_back(3);
    for (int v : face) append_le(out, v);
  }
  return out;
}

std::string binary_stl() {
  std::string out(80, ' ');
  append_le(out, std::uint32_t{2});
  for (const auto& t :
       {std::array<float, 9>{0, 0, 0, 1, 0, 0, 0, 1, 0}, std::array<float, 9>{1, 0, 0, 1, 1, 0, 0, 1, 0}}) {
    for (float n : {0.f, 0.f, 1.f}) append_le(out, n);
    for (float c : t) append_le(out, c);
    append_le(out, std::uint16_t{0});
  }
  return out;
}

// fuzz_engine input: base mode, flip preset, expected vertices, then batches of `per_batch`
// quantized points near the z = 1/2 plane (on the grid patch) or anywhere (octahedron).
std::vector<std::uint8_t> engine_seed(std::uint8_t mode, std::uint8_t preset, int batches, int per_batch) {
  std::vector<std::uint8_t> out{mode, preset, 0x00, 0x04};
  std::uint32_t state = 12345u + mode;
  for (int b = 0; b < batches; ++b) {
    out.push_back(static_cast<std::uint8_t>(per_batch));
    for (int i = 0; i < per_batch; ++i) {
      out.push_back((state & 7) == 0 ? 1 : 0);  // every eighth a feature point
      for (int axis = 0; axis < 3; ++axis) {
        state = state * 1664525u + 1013904223u;
        const std::uint16_t q = axis == 2 && mode % 3 == 0 ? static_cast<std::uint16_t>(32768 + (state >> 28))
                                                           : static_cast<std::uint16_t>(state >> 16);
        out.push_back(static_cast<std::uint8_t>(q));
        out.push_back(static_cast<std::uint8_t>(q >> 8));
      }
    }
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: seed-corpus DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  fs::create_directories(dir / "packet");
  fs::create_directories(dir / "stream_file");
  int i = 0;
  for (int bits : {8, 16, 24}) {
    const Stream s = testing::make_stream(300, bits, 60);
    write(dir / "stream_file" / ("seed-" + std::to_string(bits)), encode_stream_file(s));
    const auto packets = packetize(s, kMinPacketSize);
    write(dir / "packet" / ("announce-" + std::to_string(bits)),
          frame({PacketType::announce, 0, 1, 0}, encode_announce(packets.announce)));
    for (const auto& f : packets.base_fragments)
      write(dir / "packet" / ("base-" + std::to_string(i++)), frame({PacketType::base, 0, 1, 1}, f));
    for (const auto& chunk : packets.chunks)
      write(dir / "packet" / ("vertices-" + std::to_string(i++)), frame({PacketType::vertices, 0, 1, 2}, chunk[0]));
    // The signed layout (PROTOCOL.md §10); the fuzzers do not verify, so a zero trailer will do.
    write(dir / "packet" / ("signed-announce-" + std::to_string(bits)),
          frame({PacketType::announce, flags::signed_packet, 1, 0}, encode_announce(packets.announce)));
    write(dir / "packet" / ("signed-vertices-" + std::to_string(bits)),
          frame({PacketType::vertices, flags::signed_packet, 1, 2}, packets.chunks[0][0]));
  }
  write(dir / "stream_file" / "empty", encode_stream_file(testing::make_stream(0)));
  // fuzz_signed_session: each of its two broadcasts (12 datagrams a cycle) twice, then
  // again with broken signatures: records [mode][length u16][index u16, byte, byte].
  fs::create_directories(dir / "signed_session");
  std::vector<std::uint8_t> signed_seed;
  for (std::uint16_t first : {0, 12})
    for (std::uint8_t mode : {0, 0, 1})
      for (std::uint16_t index = first; index < first + 12; ++index)
        signed_seed.insert(signed_seed.end(), {mode, 4, 0, static_cast<std::uint8_t>(index),
                                               static_cast<std::uint8_t>(index >> 8), 9, 1});
  write(dir / "signed_session" / "cycles-then-broken-copies", signed_seed);
  fs::create_directories(dir / "engine");
  for (std::uint8_t mode : {0, 1, 3, 21})
    for (std::uint8_t preset : {0, 1})
      write(dir / "engine" / ("seed-" + std::to_string(mode) + "-" + std::to_string(preset)),
            engine_seed(mode, preset, 4, 40));
  fs::create_directories(dir / "mesh_file");
  const std::pair<const char*, std::vector<std::uint8_t>> meshes[] = {
      {"square.off", mesh_seed(0, "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n")},
      {"commented.off", mesh_seed(0,
                                  "# CGAL\nCOFF\n4 1 0\n0 0 0 1 0 0\n1 0 0 0 1 0 # c\n0 1 0 0 0 1\n1 1 0 1 1 1\n"
                                  "4 0 1 3 2 .7 0 0\n")},
      {"square.ply", mesh_seed(1,
                               "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                               "property float z\nelement face 2\nproperty list uchar int vertex_indices\n"
                               "end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n")},
      {"binary.ply", mesh_seed(1, binary_ply())},
      {"square.obj", mesh_seed(2, "# square\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2/1 4/2 3/3\n")},
      {"square.stl", mesh_seed(3,
                               "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                               "endloop\nendfacet\nendsolid s\n")},
      {"binary.stl", mesh_seed(3, binary_stl())},
  };
  for (const auto& [name, bytes] : meshes) write(dir / "mesh_file" / name, bytes);
  return 0;
}
