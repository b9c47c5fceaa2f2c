// What a paced sender has done, counted on its io thread: its own header, so that the
// metrics formatter (server_metrics.hpp) stays free of Asio.
#pragma once

#include <cstdint>

namespace meshcast::server {

struct SenderStats {
  std::uint64_t datagrams = 0;    // handed to the socket
  std::uint64_t bytes = 0;        // UDP payload bytes handed to the socket
  std::uint64_t dropped = 0;      // by --drop
  std::uint64_t send_errors = 0;  // refused by the socket (counted, then skipped)
  std::uint64_t cycles = 0;       // complete cycles
  std::uint64_t reopens = 0;      // sockets opened anew while sends failed
};

}  // namespace meshcast::server
