#include "common/version.hpp"

#include "proto/datagram.hpp"

namespace meshcast::common {

// MESHCAST_VERSION comes from common/CMakeLists.txt, for this file alone.
const char* release() { return MESHCAST_VERSION; }

std::string version_line(std::string_view tool) {
  return std::string(tool) + " " + release() + " (protocol " + std::to_string(proto::kVersion) + ")";
}

}  // namespace meshcast::common
