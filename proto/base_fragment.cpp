#include "proto/base_fragment.hpp"

#include "proto/byte_io.hpp"
#include "proto/datagram.hpp"

namespace meshcast::proto {

std::vector<std::uint8_t> encode_base_fragment(const BaseFragment& f) {
  std::vector<std::uint8_t> out;
  out.reserve(kBaseFragmentHeaderSize + f.bytes.size());
  ByteWriter w(out);
  w.u32(f.index);
  w.u32(f.count);
  w.u32(f.blob_size);
  w.u32(f.offset);
  w.bytes(f.bytes);
  return out;
}

Result<BaseFragment> decode_base_fragment(std::span<const std::uint8_t> payload) {
  ByteReader r(payload);
  BaseFragment f;
  f.index = r.u32();
  f.count = r.u32();
  f.blob_size = r.u32();
  f.offset = r.u32();
  if (r.failed()) return Error::truncated;
  f.bytes = payload.subspan(kBaseFragmentHeaderSize);
  if (f.count == 0 || f.blob_size == 0 || f.bytes.empty()) return Error::count_out_of_range;
  if (f.index >= f.count) return Error::index_out_of_range;
  if (std::uint64_t{f.offset} + f.bytes.size() > f.blob_size) return Error::index_out_of_range;
  return f;
}

std::vector<std::vector<std::uint8_t>> fragment_blob(std::span<const std::uint8_t> blob, std::size_t packet_size) {
  const std::size_t piece = payload_capacity(packet_size) - kBaseFragmentHeaderSize;
  const std::size_t count = (blob.size() + piece - 1) / piece;
  std::vector<std::vector<std::uint8_t>> fragments;
  fragments.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t offset = i * piece;
    BaseFragment f;
    f.index = static_cast<std::uint32_t>(i);
    f.count = static_cast<std::uint32_t>(count);
    f.blob_size = static_cast<std::uint32_t>(blob.size());
    f.offset = static_cast<std::uint32_t>(offset);
    f.bytes = blob.subspan(offset, std::min(piece, blob.size() - offset));
    fragments.push_back(encode_base_fragment(f));
  }
  return fragments;
}

}  // namespace meshcast::proto
