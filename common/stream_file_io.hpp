// .mcs stream files on disk (proto/stream_file is the format): told by their name, read and
// decoded in one step, for meshcast-server, meshcast-sim, meshcast-prep --inspect and bench_client.
#pragma once

#include <cstddef>
#include <string>

#include "proto/types.hpp"

namespace meshcast::common {

// Whether `path` names a stream file: the extension .mcs, in any case.
bool is_stream_file(const std::string& path);

// The stream in a file, or one line that says why not.
struct StreamLoad {
  proto::Stream stream;
  std::size_t file_bytes = 0;
  std::string error;  // "cannot open file", "not a valid stream file (bad CRC)", ...
  bool ok() const { return error.empty(); }
};

StreamLoad read_stream_file(const std::string& path);

}  // namespace meshcast::common
