#include "proto/packetizer.hpp"

#include <algorithm>

#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/crc32c.hpp"
#include "proto/vertex_packet.hpp"

namespace meshcast::proto {

Packetized packetize(const Stream& stream, std::size_t packet_size) {
  Packetized out;
  Announce& a = out.announce;
  a.model_name = stream.model_name;
  a.box = stream.box;
  a.quant_bits = stream.quant_bits;
  a.flip = stream.flip;
  a.base_vertices = static_cast<std::uint32_t>(stream.base.positions.size());
  a.base_faces = static_cast<std::uint32_t>(stream.base.faces.size());
  a.base_feature_edges = static_cast<std::uint32_t>(stream.base.feature_edges.size());
  a.stream_vertices = static_cast<std::uint32_t>(stream.vertices.size());
  a.chunk_size = stream.chunk_size ? stream.chunk_size : std::max<std::uint32_t>(a.base_vertices, 1);

  const auto blob = encode_base_blob(stream.base, stream.quant_bits);
  a.base_blob_size = static_cast<std::uint32_t>(blob.size());
  a.base_blob_crc = crc32c(blob);
  out.base_fragments = fragment_blob(blob, packet_size);
  a.base_fragments = static_cast<std::uint32_t>(out.base_fragments.size());

  // §4: chunk C_i holds ranks [i*m, (i+1)*m); a packet never straddles two chunks.
  const std::size_t n = stream.vertices.size();
  const std::size_t m = a.chunk_size;
  const std::size_t per_packet = vertices_per_packet(packet_size, stream.quant_bits);
  std::uint32_t packet_index = 0;
  for (std::size_t first = 0; first < n; first += m) {
    auto& chunk = out.chunks.emplace_back();
    const std::size_t end = std::min(n, first + m);
    for (std::size_t rank = first; rank < end; rank += per_packet) {
      VertexPacket p;
      p.packet_index = packet_index++;
      p.chunk_index = static_cast<std::uint32_t>(out.chunks.size() - 1);
      p.first_rank = static_cast<std::uint32_t>(rank);
      p.quant_bits = stream.quant_bits;
      p.vertices.assign(stream.vertices.begin() + rank,
                        stream.vertices.begin() + std::min(end, rank + per_packet));
      chunk.push_back(encode_vertex_packet(p));
    }
  }
  a.chunks = static_cast<std::uint32_t>(out.chunks.size());
  a.vertex_packets = packet_index;
  a.j = 1;
  a.packets_per_cycle = a.j * (1 + a.base_fragments) + a.vertex_packets;
  return out;
}

}  // namespace meshcast::proto
