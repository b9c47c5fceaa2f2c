#include "common/read_file.hpp"

#include <filesystem>
#include <fstream>

namespace meshcast::common {

bool read_file(const std::string& path, std::string* bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamoff size = in.tellg();
  if (size < 0) return false;
  bytes->resize(static_cast<std::size_t>(size));
  in.seekg(0);
  return static_cast<bool>(in.read(bytes->data(), size));
}

std::string unreadable_file(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_regular_file(status)) return "";
  if (std::filesystem::is_directory(status)) return "a folder, not a file";
  if (std::filesystem::exists(status)) return "not a regular file";
  return "no such file";
}

}  // namespace meshcast::common
