#include "common/version.hpp"

#include "proto/datagram.hpp"

namespace meshcast::common {

std::string version_line(std::string_view tool) {
  // MESHCAST_VERSION comes from common/CMakeLists.txt, for this file alone.
  return std::string(tool) + " " MESHCAST_VERSION " (protocol " + std::to_string(proto::kVersion) + ")";
}

}  // namespace meshcast::common
