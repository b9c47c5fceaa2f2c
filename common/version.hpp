// What every tool answers to --version and every daemon logs when it starts: the release
// (the CMake project's version) and the wire protocol it speaks, so a log or a bug report
// says which build it came from.
#pragma once

#include <string>
#include <string_view>

namespace meshcast::common {

// "0.1.0".
const char* release();
// "meshcast-server 0.1.0 (protocol 1)".
std::string version_line(std::string_view tool);

}  // namespace meshcast::common
