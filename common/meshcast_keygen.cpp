// meshcast-keygen: writes an Ed25519 key pair, the secret for meshcast-server --sign-key
// (mode 0600) and the public key for meshcast-client --verify-key (mode 0644).
#include <iostream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "common/signing.hpp"
#include "common/tool_main.hpp"

namespace {

// "" would name no file, and its temporaries (".tmp-PID", ".pub.tmp-PID") would land in the folder.
CLI::Validator file_name() {
  return CLI::Validator([](std::string& path) { return path.empty() ? "an empty file name" : std::string(); }, "");
}

int keygen(int argc, char** argv) {
  CLI::App app{"meshcast-keygen: writes an Ed25519 key pair for signed broadcasts: the secret key for "
               "meshcast-server --sign-key (mode 0600) and the public key for meshcast-client --verify-key (0644)",
               "meshcast-keygen"};
  std::string secret_path, public_path;
  bool force = false;
  app.add_option("--secret", secret_path, "secret key file to write (keep it on the server only)")
      ->required()
      ->check(file_name())
      ->type_name("FILE");
  app.add_option("--public", public_path, "public key file to write (default: the secret's name + .pub)")
      ->check(file_name())
      ->type_name("FILE");
  app.add_flag("--force", force, "replace existing key files");
  if (!meshcast::common::parse_or_help<std::invalid_argument>(app, argc, argv)) return 0;
  if (public_path.empty()) public_path = secret_path + ".pub";
  const auto key = meshcast::common::SigningKey::generate();
  meshcast::common::save_key_pair(key, secret_path, public_path, force);
  std::cout << "wrote " << secret_path << " (secret, 0600) and " << public_path << " (public, 0644); fingerprint "
            << meshcast::common::fingerprint(key.public_key()) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace meshcast::common;
  return run_tool<KeyFileError, std::invalid_argument>("meshcast-keygen", [&] { return keygen(argc, argv); });
}
