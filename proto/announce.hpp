// ANNOUNCE: what a client needs before anything else: the model, the box and
// quantization, the counts, the base blob's size and CRC, timing and flip parameters.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "proto/result.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

struct Announce {
  std::string model_name;
  Box box;
  std::uint8_t quant_bits = kDefaultQuantBits;
  std::uint32_t base_vertices = 0;
  std::uint32_t base_faces = 0;
  std::uint32_t base_feature_edges = 0;
  std::uint32_t stream_vertices = 0;
  std::uint32_t chunk_size = 0;          // m
  std::uint32_t chunks = 0;              // k
  std::uint32_t j = 1;                   // base repetitions (sub-sequences) per cycle
  std::uint32_t vertex_packets = 0;      // VERTICES datagrams per cycle
  std::uint32_t base_fragments = 0;      // F
  std::uint32_t base_blob_size = 0;
  std::uint32_t base_blob_crc = 0;
  std::uint32_t packets_per_cycle = 0;   // all datagrams of one cycle
  std::uint64_t cycle_us = 0;            // cycle duration at the configured rate
  FlipParams flip;
  bool operator==(const Announce&) const = default;
};

constexpr std::size_t kAnnounceFixedSize = 1 + 48 + 1 + 4 * 12 + 8 + 4 * 4 + 4;

std::vector<std::uint8_t> encode_announce(const Announce& announce);
Result<Announce> decode_announce(std::span<const std::uint8_t> payload);

}  // namespace meshcast::proto
