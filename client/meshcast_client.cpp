// meshcast-client: joins a meshcast group at any moment, rebuilds the model as the
// vertices arrive, and writes snapshots (on events, periodically, on SIGUSR1 and on exit).
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

#include <asio/io_context.hpp>

#include "client/client_daemon.hpp"
#include "client/client_options.hpp"
#include "client/out_folder_lock.hpp"
#include "common/atomic_file.hpp"
#include "common/logging.hpp"
#include "common/multicast.hpp"
#include "common/tool_main.hpp"

namespace {

namespace fs = std::filesystem;
using meshcast::client::UsageError;

// The folder must be one this process can write in; a missing one is fine where the
// client creates it (--out), if the nearest folder above it is writable.
void check_folder(const std::string& option, const fs::path& folder, bool created) {
  fs::path at = folder.empty() ? fs::path(".") : folder;
  std::error_code ec;
  while (created && !fs::exists(at, ec) && at.has_relative_path() && at != at.parent_path())
    at = at.has_parent_path() ? at.parent_path() : fs::path(".");  // "snapshots" is made in "."
  if (!fs::is_directory(at, ec)) throw UsageError(option + ": " + at.string() + " is not a folder");
  // unwritable_file's trial file: access() grants root everything, even in /proc.
  if (auto why = meshcast::common::unwritable_file((at / ".meshcast-client.lock").string()); !why.empty())
    throw UsageError(option + ": " + why);
}

// The snapshot folder, made before the client joins: one it cannot make or write in is the
// user's to fix now, not a failed snapshot once the first base mesh is heard. (The status and
// metrics paths were checked with the options.)
void make_out_folder(const std::string& out) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw UsageError("--out: cannot create " + out + ": " + ec.message());
  check_folder("--out", out, false);
}

std::string seconds(std::chrono::microseconds t) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", static_cast<double>(t.count()) / 1e6);
  return text;
}

// --check: every option and the config file are parsed by now; this opens the socket as a
// run would, joining the group for a moment (a sender socket once stood in for it, and its
// errors spoke of sending, and it failed where a run works: IPv6 on lo), and checks the paths.
int check(const meshcast::client::ClientOptions& o) {
  using namespace meshcast;
  asio::io_context io;
  common::ReceiverOptions receiver;
  receiver.interface = o.interface;
  receiver.source = o.source;
  common::open_receiver(io, o.group, receiver);
  check_folder("--out", o.out, true);
  std::string busy;
  if (fs::is_directory(o.out) && !client::OutFolderLock::free(o.out, &busy)) throw UsageError("--out: " + busy);
  std::string line =
      "would join " + client::join_text(o) + ", write ." + geometry::extension(o.format) + " snapshots to " + o.out;
  if (o.snapshot_every) line += " (also every " + seconds(*o.snapshot_every) + ")";
  if (!o.status_path.empty()) line += ", status to " + o.status_path;
  if (!o.metrics_path.empty()) line += ", metrics to " + o.metrics_path;
  if (o.roi) line += ", refining only inside the region of interest";
  if (o.verify_key)
    line += ", accepting only datagrams signed with " + o.verify_key_path + " (fingerprint " +
            common::fingerprint(*o.verify_key) + ")";
  if (o.exit_when != client::ExitWhen::never)
    line += std::string(", exit once ") +
            (o.exit_when == client::ExitWhen::base ? "the base mesh is in" : "the model is complete");
  if (o.timeout) line += ", give up after " + seconds(*o.timeout);
  std::printf("meshcast-client: check passed, %s\n", line.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace meshcast;
  // A socket error here is a bad --group or --interface: the user's to fix.
  return common::run_tool<client::UsageError, std::system_error>("meshcast-client", [&] {
    int exit_code = 0;
    const auto options = client::parse_command_line(argc, argv, &exit_code);
    if (!options) return exit_code;
    if (options->check) return check(*options);
    make_out_folder(options->out);
    std::string busy;
    const auto lock = client::OutFolderLock::take(options->out, &busy);
    if (!lock.held()) throw UsageError("--out: " + busy);
    common::setup_logging(options->log_level, "meshcast-client");
    return client::run_client(*options);
  });
}
