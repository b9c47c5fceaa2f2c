#include "proto/result.hpp"

namespace meshcast::proto {

std::string_view to_string(Error e) {
  switch (e) {
    case Error::none: return "no error";
    case Error::truncated: return "truncated";
    case Error::bad_magic: return "bad magic";
    case Error::bad_version: return "unsupported version";
    case Error::bad_type: return "unknown packet type";
    case Error::bad_crc: return "CRC mismatch";
    case Error::bad_length: return "length mismatch";
    case Error::bad_reserved: return "reserved field or unknown flag set";
    case Error::count_out_of_range: return "count out of range";
    case Error::index_out_of_range: return "index out of range";
    case Error::bad_quant_bits: return "quantization bits out of range";
    case Error::non_finite: return "non-finite number";
    case Error::bad_box: return "empty or inverted bounding box";
    case Error::too_large: return "size beyond protocol limits";
    case Error::bad_name: return "bad model name";
  }
  return "unknown error";
}

}  // namespace meshcast::proto
