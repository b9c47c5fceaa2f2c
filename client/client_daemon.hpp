// meshcast-client's process shell: the socket thread (Asio: receiver, signals) and the
// rebuild thread (client/rebuild_thread.hpp), with a bounded queue between them.
#pragma once

#include "client/client_options.hpp"

namespace meshcast::client {

// Exit codes of run().
constexpr int kExitOk = 0;
constexpr int kExitTimeout = 3;
constexpr int kExitUnsaved = 1;  // the final snapshot could not be written

// Joins the group, rebuilds until told to stop (signal, --exit-when, --timeout), writes the
// final snapshot and status, and returns the exit code.
int run_client(const ClientOptions& options);

}  // namespace meshcast::client
