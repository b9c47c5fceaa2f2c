// libFuzzer target: arbitrary sequences of datagrams into the client session state machine.
// The input is a list of records [mode u8][length u16 LE][bytes]; by mode a record is raw
// bytes, bytes framed with a valid CRC, or a datagram of a real broadcast, as is or mutated,
// so that the fuzzer reaches every state, with early packets handed out with the base mesh or
// in turn. Checked: no crash, the buffer cap holds, a vertex packet is handed out at most once
// per session and never before its base mesh.
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "client/session.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "server/carousel.hpp"
#include "tests/fuzz/session_fuzzing.hpp"

using namespace meshcast;

namespace {

struct Known {
  std::vector<std::vector<std::uint8_t>> datagrams;  // two real broadcasts' cycles
  std::uint64_t sessions[2] = {0, 0};
};

const Known& known() {
  static const Known k = [] {
    Known out;
    for (std::uint32_t seed : {1u, 2u}) {
      const std::uint32_t side = 9 + seed;
      auto stream = fuzzing::grid_stream(side, 200, seed, "fuzz" + std::to_string(seed));
      for (std::uint32_t y = 0; y < side; ++y) stream.base.feature_vertex[y * side] = true;  // the column x = 0
      const server::Carousel carousel(proto::packetize(stream, 512), 2, 1'000'000);
      out.datagrams.insert(out.datagrams.end(), carousel.cycle().begin(), carousel.cycle().end());
      out.sessions[seed - 1] = carousel.session_id();
    }
    return out;
  }();
  return k;
}

std::vector<std::uint8_t> make_datagram(std::uint8_t mode, std::span<const std::uint8_t> bytes) {
  const auto& datagrams = known().datagrams;
  switch (mode % 4) {
    case 0:
      return {bytes.begin(), bytes.end()};
    case 1: {
      const auto payload = bytes.first(std::min(bytes.size(), proto::kMaxPacketSize - 28));
      const proto::Header header{static_cast<proto::PacketType>(1 + (mode >> 2) % 3), 0,
                                 known().sessions[(mode >> 4) & 1u], (mode >> 5) & 7u};
      return proto::frame(header, payload);
    }
    case 2: {
      const std::size_t index = bytes.size() >= 2 ? (bytes[0] | (bytes[1] << 8)) : (bytes.empty() ? 0 : bytes[0]);
      return datagrams[index % datagrams.size()];
    }
    default: {
      if (bytes.size() < 3) return {};
      const auto& original = datagrams[(bytes[0] | (bytes[1] << 8)) % datagrams.size()];
      auto frame = proto::unframe(original);
      if (!frame) return {};
      // Mutate the payload, then give it a valid CRC: a hostile sender that knows the session.
      std::vector<std::uint8_t> payload(frame->payload.begin(), frame->payload.end());
      if (payload.empty()) return original;
      const std::size_t at = bytes[2] % payload.size();
      for (std::size_t i = 3; i < bytes.size() && at + i - 3 < payload.size(); ++i) payload[at + i - 3] ^= bytes[i];
      return proto::frame(frame->header, payload);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  client::SessionOptions options;
  options.buffer_bytes = 256 * 1024;
  options.takeover_datagrams = 8;
  // Both ways of handing out early packets; the input's length picks one.
  options.early = size % 2 ? client::EarlyPackets::in_turn : client::EarlyPackets::with_base;
  client::Session session(options);
  fuzzing::SessionChecks checks;
  fuzzing::for_each_record(data, size, [&](std::uint8_t mode, std::span<const std::uint8_t> bytes) {
    checks.after(session, session.push(make_datagram(mode, bytes)), options.buffer_bytes);
  });
  checks.after(session, session.release_held(), options.buffer_bytes);
  return 0;
}
