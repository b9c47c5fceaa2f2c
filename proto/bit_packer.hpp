// Packs unsigned integers of a fixed bit width, least significant bit first.
// Used for quantized positions, face indices and feature bitmaps.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace meshcast::proto {

// Bytes needed for `count` values of `bits` bits each, byte-aligned at the end.
constexpr std::size_t packed_bytes(std::uint64_t count, int bits) { return (count * bits + 7) / 8; }

// Smallest width that holds every value in [0, n); at least 1.
constexpr int bits_for_count(std::uint64_t n) {
  int bits = 1;
  while (bits < 32 && (std::uint64_t{1} << bits) < n) ++bits;
  return bits;
}

class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  ~BitWriter() { flush(); }
  void put(std::uint32_t value, int bits) {
    acc_ |= std::uint64_t{value & mask(bits)} << fill_;
    fill_ += bits;
    while (fill_ >= 8) {
      out_.push_back(static_cast<std::uint8_t>(acc_));
      acc_ >>= 8;
      fill_ -= 8;
    }
  }
  // Pads the last byte with zero bits.
  void flush() {
    if (fill_ > 0) out_.push_back(static_cast<std::uint8_t>(acc_));
    acc_ = 0;
    fill_ = 0;
  }

 private:
  static std::uint32_t mask(int bits) { return bits >= 32 ? 0xFFFFFFFFu : (1u << bits) - 1; }
  std::vector<std::uint8_t>& out_;
  std::uint64_t acc_ = 0;
  int fill_ = 0;
};

// Reads what BitWriter wrote. The caller has checked that the span holds
// packed_bytes(count, bits); reading past it yields zeros, never out-of-bounds access.
class BitReader {
 public:
  explicit BitReader(std::span<const std::uint8_t> in) : in_(in) {}
  std::uint32_t get(int bits) {
    while (fill_ < bits) {
      const std::uint64_t byte = pos_ < in_.size() ? in_[pos_] : 0;
      ++pos_;
      acc_ |= byte << fill_;
      fill_ += 8;
    }
    const std::uint32_t value = static_cast<std::uint32_t>(acc_ & ((std::uint64_t{1} << bits) - 1));
    acc_ >>= bits;
    fill_ -= bits;
    return value;
  }

 private:
  std::span<const std::uint8_t> in_;
  std::size_t pos_ = 0;
  std::uint64_t acc_ = 0;
  int fill_ = 0;
};

}  // namespace meshcast::proto
