// libFuzzer target: the .mcs reader. A file that decodes must re-encode to one that decodes equal.
#include <cstdint>
#include <cstdlib>

#include "proto/crc32c.hpp"
#include "proto/stream_file.hpp"

using namespace meshcast::proto;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  if (auto s = decode_stream_file(bytes)) {
    if (!(decode_stream_file(encode_stream_file(*s)).value() == *s)) std::abort();
  }
  // Most mutations break the CRC; also try the same bytes with a repaired CRC so the
  // fuzzer reaches the body decoder.
  if (size >= 4) {
    const std::uint32_t crc = crc32c(std::span(bytes).first(size - 4));
    for (int i = 0; i < 4; ++i) bytes[size - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    if (auto s = decode_stream_file(bytes)) {
      if (!(decode_stream_file(encode_stream_file(*s)).value() == *s)) std::abort();
    }
  }
  return 0;
}
