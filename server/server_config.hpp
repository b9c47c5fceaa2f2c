// meshcast-server's options: the command line, or --config FILE with one [section] per
// channel. Everything is validated here, so a bad value is one line and exit 2.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/multicast.hpp"
#include "common/signing.hpp"
#include "server/decompose/checked_decomposition.hpp"

namespace meshcast::server {

// One line that says what is wrong with the options or the config file.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ChannelConfig {
  std::string name;    // the config section, or "main" from the command line
  std::string model;   // .mcs stream file or mesh file
  common::GroupEndpoint group;
  common::SenderOptions sender;
  std::uint64_t rate_bps = 10'000'000;
  std::uint32_t j = 0;  // 0: from latency if given, else 1
  std::optional<std::chrono::microseconds> latency;
  std::size_t packet_size = 1200;
  int quant_bits = 16;
  std::size_t base_faces = 1000;
  std::optional<double> feature_angle_deg;  // unset: the decomposer's default
  CheckOptions check;                       // of a mesh's decomposition, if the daemon has a check
  double drop = 0;
  std::uint64_t seed = 1;
  std::uint64_t cycles = 0;  // send this many cycles, then stop; 0: until SIGTERM
  std::string sign_key_path;                  // empty: datagrams go unsigned
  std::optional<common::SigningKey> sign_key; // loaded (and checked) with the config
  // The options for mesh input that were set for this channel in particular (its section,
  // the command line, or a config without sections): a stream file model ignores them.
  std::vector<std::string> mesh_options_given;
};

struct ServerConfig {
  std::string log_level = "info";
  std::string metrics_path;  // --metrics: a Prometheus textfile, rewritten every second; empty: none
  std::vector<ChannelConfig> channels;
};

// Option values as text by key ("rate" -> "10M"), before validation.
using Settings = std::map<std::string, std::string>;

// What the command line said: the options given explicitly and the config file, if any.
struct CommandLine {
  Settings settings;
  std::string config_path;
  bool check = false;  // --check: validate everything, load the models, send nothing
};

// Parses argv. --help prints usage and returns nullopt with *exit_code = 0;
// a bad option throws ConfigError.
std::optional<CommandLine> parse_command_line(int argc, const char* const* argv, int* exit_code);

// The command line plus the config file (read now, so SIGHUP calls it again):
// a section's keys win over the command line, which wins over the file's top level.
// Throws ConfigError.
ServerConfig resolve_config(const CommandLine& command_line);

// --base-faces' value, as meshcast-server and meshcast-prep both take it: a whole number of
// at least kFewestBaseFaces, or nullopt.
std::optional<std::size_t> parse_base_faces(const std::string& text);

// The channel a set of settings describes; throws ConfigError naming the channel.
ChannelConfig make_channel(const std::string& name, const Settings& settings);

}  // namespace meshcast::server
