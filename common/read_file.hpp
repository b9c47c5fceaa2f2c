// A whole file in memory, for the readers of mesh and stream files.
#pragma once

#include <string>

namespace meshcast::common {

// Streams turn a failed allocation into a quiet end of input, which a reader would report as
// a truncated file: the file is read in one piece, so that running out of memory throws
// std::bad_alloc instead. False if it cannot be opened or read.
bool read_file(const std::string& path, std::string* bytes);

// What keeps `path` from being read as a file, in a few words ("no such file", "a folder,
// not a file"), or "" if it is a regular file.
std::string unreadable_file(const std::string& path);

}  // namespace meshcast::common
