// Morton (Z-curve) order: interleaving the bits of a point's three cell coordinates gives a
// key under which points near each other in space mostly sort near each other.
#pragma once

#include <cstdint>

namespace meshcast::geometry {

// Bits per axis of a 63-bit Morton key.
constexpr int kMortonBitsPerAxis = 21;
// The largest cell coordinate on an axis.
constexpr std::uint64_t kMortonMaxCell = (std::uint64_t{1} << kMortonBitsPerAxis) - 1;

// Spreads the low 21 bits of x to every third bit: key = spread(x) | spread(y) << 1 | spread(z) << 2.
inline std::uint64_t spread_bits(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace meshcast::geometry
