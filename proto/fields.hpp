// Fields that ANNOUNCE and the .mcs file share: model name, box, quantization bits,
// flip parameters. One encoder and one validating decoder for each.
#pragma once

#include <string>
#include <string_view>

#include "proto/byte_io.hpp"
#include "proto/result.hpp"
#include "proto/types.hpp"

namespace meshcast::proto {

// The model name a stream carries for `raw` (a file's stem, "Büste"): each byte or UTF-8
// character read_name refuses becomes '_' ("B_ste"), cut to kMaxModelName.
std::string model_name(std::string_view raw);

void write_name(ByteWriter& w, const std::string& name);  // u8 length + bytes, cut to kMaxModelName
void write_box(ByteWriter& w, const Box& box);            // 6 x f64: min xyz, max xyz
void write_flip(ByteWriter& w, const FlipParams& flip);   // 4 x f32, u32 budget

// Each returns Error::none or why the field is unusable; a short read is Error::truncated.
Error read_name(ByteReader& r, std::string& name);
Error read_box(ByteReader& r, Box& box);
Error read_quant_bits(ByteReader& r, std::uint8_t& bits);
Error read_flip(ByteReader& r, FlipParams& flip);

constexpr std::uint32_t kMaxFlipBudget = 1u << 16;

}  // namespace meshcast::proto
