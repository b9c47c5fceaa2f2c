// libFuzzer target: the datagram decoder. Any bytes in, a typed error or a packet out;
// whatever decodes must survive its own re-encoding unchanged.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "proto/announce.hpp"
#include "proto/base_blob.hpp"
#include "proto/base_fragment.hpp"
#include "proto/datagram.hpp"
#include "proto/vertex_packet.hpp"

using namespace meshcast::proto;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}

void decode_payload(PacketType type, std::span<const std::uint8_t> payload) {
  switch (type) {
    case PacketType::announce:
      if (auto a = decode_announce(payload)) check(decode_announce(encode_announce(*a)).value() == *a);
      break;
    case PacketType::base:
      if (auto f = decode_base_fragment(payload)) {
        auto again = decode_base_fragment(encode_base_fragment(*f));
        check(again.ok() && again->offset == f->offset && again->bytes.size() == f->bytes.size());
      }
      if (auto b = decode_base_blob(payload, 16)) check(decode_base_blob(encode_base_blob(*b, 16), 16).value() == *b);
      break;
    case PacketType::vertices:
      if (auto v = decode_vertex_packet(payload)) check(decode_vertex_packet(encode_vertex_packet(*v)).value() == *v);
      break;
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::span<const std::uint8_t> bytes(data, size);
  if (auto f = unframe(bytes)) {
    decode_payload(f->header.type, f->payload);
    // frame() leaves a signed datagram's signature zero for the signer: compare what it covers.
    const auto rebuilt = frame(f->header, f->payload);
    check(rebuilt.size() == size);
    if (f->is_signed()) {
      check(std::equal(f->signed_bytes.begin(), f->signed_bytes.end(), rebuilt.begin()));
    } else {
      check(rebuilt == std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    }
  }
  // The CRC stops almost every mutation at the frame; also feed the bytes straight to
  // the payload decoders, as a CRC-valid hostile packet would reach them.
  if (size > 0) decode_payload(static_cast<PacketType>(1 + data[0] % 3), bytes.subspan(1));
  return 0;
}
