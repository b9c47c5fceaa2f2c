// The .mcs stream file that meshcast-prep writes and meshcast-server reads:
// a versioned, CRC32C-checked container of one proto::Stream.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "proto/result.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

constexpr std::uint32_t kStreamFileVersion = 1;
constexpr std::uint32_t kMaxStreamVertices = 1u << 28;

std::vector<std::uint8_t> encode_stream_file(const Stream& stream);
Result<Stream> decode_stream_file(std::span<const std::uint8_t> bytes);

}  // namespace meshcast::proto
