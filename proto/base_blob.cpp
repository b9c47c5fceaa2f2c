#include "proto/base_blob.hpp"

#include "proto/bit_packer.hpp"
#include "proto/byte_io.hpp"

namespace meshcast::proto {

namespace {
constexpr std::size_t kCountsSize = 12;

// Byte size of each section, from the counts alone, so a decoder can check before it allocates.
struct Sections {
  std::size_t positions, faces, edges, flags;
  std::size_t total() const { return kCountsSize + positions + faces + edges + flags; }
};

Sections sections(std::uint64_t vertices, std::uint64_t faces, std::uint64_t edges, int quant_bits) {
  const int index_bits = bits_for_count(vertices);
  return {packed_bytes(vertices * 3, quant_bits), packed_bytes(faces * 3, index_bits),
          packed_bytes(edges * 2, index_bits), packed_bytes(vertices, 1)};
}
}  // namespace

std::vector<std::uint8_t> encode_base_blob(const BaseMesh& base, int quant_bits) {
  const std::size_t nv = base.positions.size();
  const int index_bits = bits_for_count(nv);
  std::vector<std::uint8_t> out;
  out.reserve(sections(nv, base.faces.size(), base.feature_edges.size(), quant_bits).total());
  ByteWriter w(out);
  w.u32(static_cast<std::uint32_t>(nv));
  w.u32(static_cast<std::uint32_t>(base.faces.size()));
  w.u32(static_cast<std::uint32_t>(base.feature_edges.size()));
  {
    BitWriter bits(out);
    for (const auto& p : base.positions) {
      bits.put(p.x, quant_bits);
      bits.put(p.y, quant_bits);
      bits.put(p.z, quant_bits);
    }
  }
  {
    BitWriter bits(out);
    for (const auto& f : base.faces)
      for (auto v : f) bits.put(v, index_bits);
  }
  {
    BitWriter bits(out);
    for (const auto& e : base.feature_edges)
      for (auto v : e) bits.put(v, index_bits);
  }
  {
    BitWriter bits(out);
    for (std::size_t i = 0; i < nv; ++i) bits.put(i < base.feature_vertex.size() && base.feature_vertex[i], 1);
  }
  return out;
}

Result<BaseMesh> decode_base_blob(std::span<const std::uint8_t> blob, int quant_bits) {
  if (quant_bits < kMinQuantBits || quant_bits > kMaxQuantBits) return Error::bad_quant_bits;
  ByteReader r(blob);
  const std::uint32_t nv = r.u32();
  const std::uint32_t nf = r.u32();
  const std::uint32_t ne = r.u32();
  if (r.failed()) return Error::truncated;
  if (nv < 3 || nv > kMaxBaseVertices || nf < 1 || nf > kMaxBaseFaces || ne > 3ull * nf)
    return Error::count_out_of_range;
  const Sections s = sections(nv, nf, ne, quant_bits);
  if (blob.size() < s.total()) return Error::truncated;
  if (blob.size() != s.total()) return Error::bad_length;

  const int index_bits = bits_for_count(nv);
  BaseMesh base;
  std::size_t offset = kCountsSize;
  BitReader positions(blob.subspan(offset, s.positions));
  base.positions.resize(nv);
  for (auto& p : base.positions) {
    p.x = positions.get(quant_bits);
    p.y = positions.get(quant_bits);
    p.z = positions.get(quant_bits);
  }
  offset += s.positions;
  BitReader faces(blob.subspan(offset, s.faces));
  base.faces.resize(nf);
  for (auto& f : base.faces)
    for (auto& v : f)
      if ((v = faces.get(index_bits)) >= nv) return Error::index_out_of_range;
  offset += s.faces;
  BitReader edges(blob.subspan(offset, s.edges));
  base.feature_edges.resize(ne);
  for (auto& e : base.feature_edges)
    for (auto& v : e)
      if ((v = edges.get(index_bits)) >= nv) return Error::index_out_of_range;
  offset += s.edges;
  BitReader flags(blob.subspan(offset, s.flags));
  base.feature_vertex.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) base.feature_vertex[i] = flags.get(1) != 0;
  return base;
}

}  // namespace meshcast::proto
