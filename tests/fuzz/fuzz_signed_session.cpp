// libFuzzer target: a verifying client session under arbitrary sequences of genuine, forged
// and mangled signed datagrams. The input is a list of records [mode u8][length u16 LE][bytes];
// by mode a record is a genuine datagram of one of two signed broadcasts, one with a broken
// signature, one with its payload changed and its CRC made right again (signature kept), or
// bytes framed as a signed datagram of a known session with a made-up signature. Checked: no
// forged datagram is ever accepted, everything handed out is what the key holder sent, each
// vertex packet at most once per session and never before its base mesh, the cap holds.
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <set>
#include <span>
#include <vector>

#include "client/session.hpp"
#include "common/signing.hpp"
#include "proto/crc32c.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/vertex_packet.hpp"
#include "server/carousel.hpp"
#include "tests/fuzz/session_fuzzing.hpp"

using namespace meshcast;
using fuzzing::check;

namespace {

using Bytes = std::vector<std::uint8_t>;

struct Known {
  common::SigningKey key = common::SigningKey::from_seed(common::Seed{7});
  std::vector<Bytes> datagrams;     // two signed broadcasts' cycles
  std::set<Bytes> genuine;          // the same, for lookup
  std::set<Bytes> vertex_payloads;  // every genuine VERTICES payload
  std::vector<proto::BaseMesh> bases;
  std::uint64_t sessions[2] = {0, 0};
};

const Known& known() {
  static const Known k = [] {
    Known out;
    for (std::uint32_t seed : {1u, 2u}) {
      const auto stream = fuzzing::grid_stream(8 + seed, 150, seed, "signed" + std::to_string(seed));
      const auto packets = proto::packetize(stream, 512 - proto::kSignatureSize);
      const server::Carousel carousel(packets, 2, 1'000'000, server::kIpv4UdpOverhead,
                                      [&](std::span<std::uint8_t> d) { out.key.seal(d); });
      out.datagrams.insert(out.datagrams.end(), carousel.cycle().begin(), carousel.cycle().end());
      out.sessions[seed - 1] = carousel.session_id();
      out.bases.push_back(stream.base);
      for (const auto& chunk : packets.chunks) out.vertex_payloads.insert(chunk.begin(), chunk.end());
    }
    out.genuine.insert(out.datagrams.begin(), out.datagrams.end());
    return out;
  }();
  return k;
}

// The CRC of a signed datagram sits before its signature.
void fix_crc(Bytes& d) {
  const std::size_t at = d.size() - proto::kSignatureSize - proto::kTrailerSize;
  const std::uint32_t crc = proto::crc32c(std::span(d).first(at));
  for (int i = 0; i < 4; ++i) d[at + i] = static_cast<std::uint8_t>(crc >> (8 * i));
}

Bytes make_datagram(std::uint8_t mode, std::span<const std::uint8_t> bytes) {
  const auto& k = known();
  const std::size_t pick = bytes.size() >= 2 ? (bytes[0] | (bytes[1] << 8)) : (bytes.empty() ? 0 : bytes[0]);
  Bytes d = k.datagrams[pick % k.datagrams.size()];
  switch (mode % 4) {
    case 0: return d;
    case 1: {
      // A broken signature: a forged copy of a genuine datagram.
      const std::size_t at =
          d.size() - proto::kSignatureSize + (bytes.size() > 2 ? bytes[2] % proto::kSignatureSize : 0);
      d[at] ^= bytes.size() > 3 ? (bytes[3] | 1u) : 1u;
      return d;
    }
    case 2: {
      // Forged content: payload bytes changed, the CRC fixed, the old signature kept.
      const std::size_t payload = d.size() - proto::kHeaderSize - proto::kTrailerSize - proto::kSignatureSize;
      if (payload == 0 || bytes.size() < 4) return d;
      const std::size_t at = bytes[2] % payload;
      for (std::size_t i = 3; i < bytes.size() && at + i - 3 < payload; ++i)
        d[proto::kHeaderSize + at + i - 3] ^= bytes[i];
      fix_crc(d);
      return d;
    }
    default: {
      // Any payload, framed as a signed datagram of a known session, with a made-up signature.
      const auto payload = bytes.first(std::min(bytes.size(), std::size_t{400}));
      const proto::Header header{static_cast<proto::PacketType>(1 + (mode >> 2) % 3), proto::flags::signed_packet,
                                 k.sessions[(mode >> 4) & 1u], (mode >> 5) & 7u};
      Bytes out = proto::frame(header, payload);
      for (std::size_t i = 0; i < proto::kSignatureSize && i < bytes.size(); ++i)
        out[out.size() - proto::kSignatureSize + i] = bytes[i];
      return out;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& k = known();
  client::SessionOptions options;
  options.buffer_bytes = 256 * 1024;
  options.takeover_datagrams = 8;
  options.verifier = std::make_shared<const common::Verifier>(k.key.public_key());
  options.early = size % 2 ? client::EarlyPackets::in_turn : client::EarlyPackets::with_base;
  client::Session session(options);
  fuzzing::SessionChecks checks;
  fuzzing::for_each_record(data, size, [&](std::uint8_t mode, std::span<const std::uint8_t> bytes) {
    const auto datagram = make_datagram(mode, bytes);
    const auto event = session.push(datagram);
    if (!k.genuine.count(datagram))
      check(event.verdict != client::Verdict::accepted && event.verdict != client::Verdict::held);
    if (event.base) check(*event.base == k.bases[0] || *event.base == k.bases[1]);
    for (const auto& packet : event.vertices) check(k.vertex_payloads.count(proto::encode_vertex_packet(packet)) == 1);
    for (const auto& packet : event.old_vertices)
      check(k.vertex_payloads.count(proto::encode_vertex_packet(packet)) == 1);
    checks.after(session, event, options.buffer_bytes);
  });
  const auto rest = session.release_held();
  for (const auto& packet : rest.vertices) check(k.vertex_payloads.count(proto::encode_vertex_packet(packet)) == 1);
  checks.after(session, rest, options.buffer_bytes);
  return 0;
}
