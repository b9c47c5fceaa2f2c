// Cuts a Stream into datagram payloads once: the base blob's fragments and, per chunk,
// its VERTICES payloads (a packet never straddles two chunks). The carousel orders them.
#pragma once

#include <cstdint>
#include <vector>

#include "proto/announce.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

using Payload = std::vector<std::uint8_t>;

struct Packetized {
  Announce announce;                          // counts filled in; j, packets_per_cycle, cycle_us by the carousel
  std::vector<Payload> base_fragments;        // BASE payloads
  std::vector<std::vector<Payload>> chunks;   // VERTICES payloads of chunk i
};

Packetized packetize(const Stream& stream, std::size_t packet_size);

}  // namespace meshcast::proto
