#include "proto/announce.hpp"

#include "proto/base_blob.hpp"
#include "proto/byte_io.hpp"
#include "proto/fields.hpp"
#include "proto/stream_file.hpp"

namespace meshcast::proto {

namespace {
constexpr std::uint32_t kMaxBaseFragments = 1u << 16;
constexpr std::uint32_t kMaxBlobSize = 64u << 20;
constexpr std::uint64_t kMaxCycleUs = 7ull * 24 * 3600 * 1000000;  // a week

Error check_counts(const Announce& a) {
  if (a.base_vertices < 3 || a.base_vertices > kMaxBaseVertices) return Error::count_out_of_range;
  if (a.base_faces < 1 || a.base_faces > kMaxBaseFaces) return Error::count_out_of_range;
  if (a.base_feature_edges > 3ull * a.base_faces) return Error::count_out_of_range;
  if (a.stream_vertices > kMaxStreamVertices) return Error::count_out_of_range;
  if (a.stream_vertices > 0 && a.chunk_size == 0) return Error::count_out_of_range;
  const std::uint64_t k = a.chunk_size ? (std::uint64_t{a.stream_vertices} + a.chunk_size - 1) / a.chunk_size : 0;
  if (a.chunks != k) return Error::count_out_of_range;
  if (a.j < 1 || a.j > std::max<std::uint32_t>(a.chunks, 1)) return Error::count_out_of_range;
  // Every chunk needs at least one packet, and no packet is empty.
  if (a.vertex_packets < a.chunks || a.vertex_packets > a.stream_vertices) return Error::count_out_of_range;
  if (a.base_fragments < 1 || a.base_fragments > kMaxBaseFragments) return Error::count_out_of_range;
  if (a.base_blob_size < a.base_fragments || a.base_blob_size > kMaxBlobSize) return Error::too_large;
  // One cycle holds j base repetitions and every vertex packet once.
  const std::uint64_t per_cycle = std::uint64_t{a.j} * (1 + a.base_fragments) + a.vertex_packets;
  if (a.packets_per_cycle != per_cycle) return Error::count_out_of_range;
  if (a.cycle_us > kMaxCycleUs) return Error::count_out_of_range;
  return Error::none;
}
}  // namespace

std::vector<std::uint8_t> encode_announce(const Announce& a) {
  std::vector<std::uint8_t> out;
  ByteWriter w(out);
  write_name(w, a.model_name);
  write_box(w, a.box);
  w.u8(a.quant_bits);
  for (std::uint32_t v : {a.base_vertices, a.base_faces, a.base_feature_edges, a.stream_vertices, a.chunk_size,
                          a.chunks, a.j, a.vertex_packets, a.base_fragments, a.base_blob_size, a.base_blob_crc,
                          a.packets_per_cycle})
    w.u32(v);
  w.u64(a.cycle_us);
  write_flip(w, a.flip);
  return out;
}

Result<Announce> decode_announce(std::span<const std::uint8_t> payload) {
  ByteReader r(payload);
  Announce a;
  if (auto e = read_name(r, a.model_name); e != Error::none) return e;
  if (auto e = read_box(r, a.box); e != Error::none) return e;
  if (auto e = read_quant_bits(r, a.quant_bits); e != Error::none) return e;
  for (std::uint32_t* v : {&a.base_vertices, &a.base_faces, &a.base_feature_edges, &a.stream_vertices, &a.chunk_size,
                           &a.chunks, &a.j, &a.vertex_packets, &a.base_fragments, &a.base_blob_size,
                           &a.base_blob_crc, &a.packets_per_cycle})
    *v = r.u32();
  a.cycle_us = r.u64();
  if (r.failed()) return Error::truncated;
  if (auto e = read_flip(r, a.flip); e != Error::none) return e;
  if (r.remaining() != 0) return Error::bad_length;
  if (auto e = check_counts(a); e != Error::none) return e;
  return a;
}

}  // namespace meshcast::proto
