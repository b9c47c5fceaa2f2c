#include "common/stream_file_io.hpp"

#include <cstdint>
#include <filesystem>
#include <span>
#include <utility>

#include "common/mesh_formats/text_tokens.hpp"
#include "common/read_file.hpp"
#include "proto/stream_file.hpp"

namespace meshcast::common {

bool is_stream_file(const std::string& path) {
  return geometry::text::lower(std::filesystem::path(path).extension().string()) == ".mcs";
}

StreamLoad read_stream_file(const std::string& path) {
  StreamLoad load;
  if (auto why = unreadable_file(path); !why.empty()) {
    load.error = std::move(why);
    return load;
  }
  std::string bytes;
  if (!read_file(path, &bytes)) {
    load.error = "cannot open file";
    return load;
  }
  load.file_bytes = bytes.size();
  auto decoded = proto::decode_stream_file(
      std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
  if (!decoded) {
    load.error = "not a valid stream file (" + std::string(proto::to_string(decoded.error())) + ")";
    return load;
  }
  load.stream = std::move(decoded).value();
  return load;
}

}  // namespace meshcast::common
