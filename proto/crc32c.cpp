#include "proto/crc32c.hpp"

#include <isa-l/crc.h>

#include <limits>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace meshcast::proto {

namespace {

#if defined(__x86_64__)
__attribute__((target("avx"))) void clear_upper_halves() { _mm256_zeroupper(); }
#endif

// ISA-L's crc32_iscsi (its AVX-512 version here) returns with the upper halves of the vector
// registers in use: it does not end with vzeroupper, as compiled code does. Until something
// clears them, every legacy-SSE instruction pays for it, and the rebuild engine is such code
// (baseline x86-64): meshcast-sim, which checks a CRC per datagram between insertions, ran at
// 83-93k insertions/s instead of 110-119k (fandisk × Loop⁴, first 400k points).
void after_isal() {
#if defined(__x86_64__)
  static const bool has_avx = (__builtin_cpu_init(), __builtin_cpu_supports("avx"));
  if (has_avx) clear_upper_halves();
#endif
}

}  // namespace

std::uint32_t crc32c(std::span<const std::uint8_t> bytes) {
  // ISA-L takes an int length and a non-const pointer; feed large inputs in pieces.
  std::uint32_t crc = 0xFFFFFFFFu;
  auto* data = const_cast<unsigned char*>(bytes.data());
  std::size_t left = bytes.size();
  constexpr std::size_t kPiece = std::size_t{1} << 30;
  while (left > 0) {
    const std::size_t n = left < kPiece ? left : kPiece;
    crc = crc32_iscsi(data, static_cast<int>(n), crc);
    data += n;
    left -= n;
  }
  after_isal();
  return crc ^ 0xFFFFFFFFu;
}

}  // namespace meshcast::proto
