// BASE: fragment `index` of `count` of the base-mesh blob, at byte `offset`.
// Fragments are cut at a fixed size, so any repetition can fill any gap.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/result.hpp"

namespace meshcast::proto {

struct BaseFragment {
  std::uint32_t index = 0;
  std::uint32_t count = 0;
  std::uint32_t blob_size = 0;
  std::uint32_t offset = 0;
  std::span<const std::uint8_t> bytes;
};

constexpr std::size_t kBaseFragmentHeaderSize = 16;

std::vector<std::uint8_t> encode_base_fragment(const BaseFragment& fragment);
Result<BaseFragment> decode_base_fragment(std::span<const std::uint8_t> payload);

// The blob cut into fragments that each fit a datagram of `packet_size`.
std::vector<std::vector<std::uint8_t>> fragment_blob(std::span<const std::uint8_t> blob, std::size_t packet_size);

}  // namespace meshcast::proto
