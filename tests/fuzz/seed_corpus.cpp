// Writes the fuzzers' seed corpora from real encodings: seed-corpus DIR makes
// DIR/packet/* (datagrams of every type) and DIR/stream_file/* (.mcs files).
#include <filesystem>
#include <fstream>
#include <iostream>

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
  }
  write(dir / "stream_file" / "empty", encode_stream_file(testing::make_stream(0)));
  return 0;
}
