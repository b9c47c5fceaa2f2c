#include "server/server_config.hpp"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string_view>

#include <CLI/CLI.hpp>

#include "common/atomic_file.hpp"
#include "common/cli_units.hpp"
#include "common/logging.hpp"
#include "common/mesh_formats/text_tokens.hpp"
#include "common/tool_main.hpp"
#include "common/units.hpp"
#include "proto/datagram.hpp"
#include "proto/types.hpp"

namespace meshcast::server {
namespace {

// Keys a channel takes, in the config file and (with "--") on the command line.
const std::set<std::string>& channel_keys() {
  static const std::set<std::string> keys{"model",   "group",      "interface",  "ttl",        "loopback",
                                          "source",  "rate",       "j",          "latency",    "packet-size",
                                          "quant-bits", "base-faces", "feature-angle", "drop", "seed",
                                          "cycles", "sign-key", "rebuild-tolerance", "check-rounds"};
  return keys;
}

// Keys of the process, not of a channel: at the top level only.
constexpr const char* kProcessKeys[] = {"log-level", "metrics"};
// What only a mesh model uses: a .mcs stream was decomposed and quantized by meshcast-prep.
constexpr const char* kMeshKeys[] = {"quant-bits", "base-faces", "feature-angle", "rebuild-tolerance",
                                     "check-rounds"};

std::string normalize_key(std::string key) {
  std::replace(key.begin(), key.end(), '_', '-');
  return key;
}

template <class T>
bool parse_number(const std::string& text, T* out) {
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), *out);
  return ec == std::errc{} && end == text.data() + text.size() && !text.empty();
}

bool parse_bool(const std::string& raw, bool* out) {
  const std::string text = geometry::text::lower(raw);
  if (text == "1" || text == "true" || text == "yes" || text == "on") return *out = true, true;
  if (text == "0" || text == "false" || text == "no" || text == "off") return *out = false, true;
  return false;
}

std::string get(const Settings& s, const std::string& key) {
  auto it = s.find(key);
  return it == s.end() ? std::string() : it->second;
}

// The file's [section] lines, checked here because CLI11 neither numbers lines nor minds
// these: a second [one] merged into the first (two channels became one, the second's keys
// winning), and it skips "[]", whose keys then went to the section before or the top level.
void check_sections(const std::string& text, const std::string& path) {
  std::map<std::string, std::size_t> first_line;
  geometry::text::Lines lines(text);
  const auto space = [](char c) { return c == ' ' || (c >= '\t' && c <= '\r'); };
  for (std::string_view line; lines.next(&line);) {
    while (!line.empty() && space(line.front())) line.remove_prefix(1);
    while (!line.empty() && space(line.back())) line.remove_suffix(1);
    if (line.size() < 2 || line.front() != '[' || line.back() != ']') continue;
    std::string_view name = line.substr(1, line.size() - 2);
    if (name.size() >= 2 && name.front() == '[' && name.back() == ']')
      name = name.substr(1, name.size() - 2);  // TOML's [[name]], one section to CLI11 as to us
    const std::string at = "config file " + path + ", line " + std::to_string(lines.number()) + ": ";
    if (std::all_of(name.begin(), name.end(), space))
      throw ConfigError(at + "an empty section name " + std::string(line));
    if (geometry::text::lower(name) == "default") continue;  // CLI11's name for the top level
    const auto [first, fresh] = first_line.emplace(std::string(name), lines.number());
    if (!fresh)
      throw ConfigError(at + "a second " + std::string(line) + " (the first is at line " +
                        std::to_string(first->second) + "; one section per channel)");
  }
}

}  // namespace

std::optional<std::size_t> parse_base_faces(const std::string& text) {
  std::size_t n = 0;
  if (!parse_number(text, &n) || n < kFewestBaseFaces) return std::nullopt;
  return n;
}

ChannelConfig make_channel(const std::string& name, const Settings& settings) {
  ChannelConfig c;
  c.name = name;
  auto fail = [&](const std::string& why) -> ConfigError {
    return ConfigError(name == "main" ? why : "channel [" + name + "]: " + why);
  };
  for (const auto& [key, value] : settings) {
    if (!channel_keys().count(key)) throw fail("unknown option '" + key + "'");
  }
  c.model = get(settings, "model");
  if (c.model.empty()) throw fail("no model: give --model FILE (.mcs or a mesh)");
  const auto group_text = get(settings, "group");
  if (group_text.empty()) throw fail("no group: give --group ADDR:PORT");
  std::string error;
  auto group = common::parse_group(group_text, &error);
  if (!group) throw fail(error);
  c.group = *group;

  c.sender.interface = get(settings, "interface");
  c.sender.source = get(settings, "source");
  if (!c.sender.source.empty() && !common::parse_source(c.sender.source, c.group, &error)) throw fail(error);
  if (auto t = get(settings, "ttl"); !t.empty()) {
    if (!parse_number(t, &c.sender.ttl) || c.sender.ttl < 0 || c.sender.ttl > 255)
      throw fail("ttl must be 0..255: " + t);
  }
  if (auto t = get(settings, "loopback"); !t.empty()) {
    if (!parse_bool(t, &c.sender.loopback)) throw fail("loopback must be on or off: " + t);
  }
  if (auto t = get(settings, "rate"); !t.empty()) {
    auto rate = common::parse_rate(t);
    if (!rate) throw fail("not a bit rate (e.g. 10M, 1.5G, 500k): " + t);
    if (*rate == 0) throw fail("the rate must be above 0");
    if (*rate > 100'000'000'000ull) throw fail("the rate must be at most 100G: " + t);
    c.rate_bps = *rate;
  }
  const auto j_text = get(settings, "j");
  const auto latency_text = get(settings, "latency");
  if (!j_text.empty() && !latency_text.empty()) throw fail("give j or latency, not both");
  if (!j_text.empty() && (!parse_number(j_text, &c.j) || c.j == 0))
    throw fail("j must be a whole number >= 1: " + j_text);
  if (!latency_text.empty()) {
    c.latency = common::parse_duration(latency_text);
    if (!c.latency || c.latency->count() <= 0)
      throw fail("latency must be a duration above 0 (e.g. 500ms): " + latency_text);
  }
  if (auto t = get(settings, "packet-size"); !t.empty()) {
    auto size = common::parse_size(t);
    if (!size || *size < proto::kMinPacketSize || *size > proto::kMaxPacketSize) {
      throw fail("packet size must be " + std::to_string(proto::kMinPacketSize) + ".." +
                 std::to_string(proto::kMaxPacketSize) + " bytes: " + t);
    }
    c.packet_size = static_cast<std::size_t>(*size);
  }
  if (auto t = get(settings, "quant-bits"); !t.empty()) {
    if (!parse_number(t, &c.quant_bits) || c.quant_bits < proto::kMinQuantBits || c.quant_bits > proto::kMaxQuantBits) {
      throw fail("quant bits must be " + std::to_string(proto::kMinQuantBits) + ".." +
                 std::to_string(proto::kMaxQuantBits) + ": " + t);
    }
  }
  if (auto t = get(settings, "base-faces"); !t.empty()) {
    const auto faces = parse_base_faces(t);
    if (!faces) throw fail("base faces must be a whole number >= " + std::to_string(kFewestBaseFaces) + ": " + t);
    c.base_faces = *faces;
  }
  if (auto t = get(settings, "feature-angle"); !t.empty()) {
    double angle = 0;
    if (!parse_number(t, &angle) || angle < 0 || angle > 180) throw fail("feature angle must be 0..180 degrees: " + t);
    c.feature_angle_deg = angle;
  }
  if (auto t = get(settings, "rebuild-tolerance"); !t.empty()) {
    double percent = 0;
    if (!parse_number(t, &percent) || !(percent >= 0 && percent <= 100))
      throw fail("rebuild tolerance must be 0..100 (% of the diagonal): " + t);
    c.check.tolerance = percent / 100;
  }
  if (auto t = get(settings, "check-rounds"); !t.empty()) {
    if (!parse_number(t, &c.check.max_rounds) || c.check.max_rounds < 0 || c.check.max_rounds > 64)
      throw fail("check rounds must be a whole number 0..64: " + t);
  }
  if (auto t = get(settings, "drop"); !t.empty()) {
    if (!parse_number(t, &c.drop) || !(c.drop >= 0 && c.drop < 1))
      throw fail("drop must be a fraction 0 <= P < 1: " + t);
  }
  if (auto t = get(settings, "seed"); !t.empty()) {
    if (!parse_number(t, &c.seed)) throw fail("seed must be a whole number: " + t);
  }
  if (auto t = get(settings, "cycles"); !t.empty()) {
    if (!parse_number(t, &c.cycles) || c.cycles == 0) throw fail("cycles must be a whole number >= 1: " + t);
  }
  if (auto t = get(settings, "sign-key"); !t.empty()) {
    try {
      c.sign_key = common::load_signing_key(t);
    } catch (const common::KeyFileError& e) {
      throw fail(e.what());
    }
    c.sign_key_path = t;
  }
  return c;
}

std::optional<CommandLine> parse_command_line(int argc, const char* const* argv, int* exit_code) {
  CLI::App app{"meshcast-server: broadcasts meshes over UDP multicast as a carousel (B S_0 B S_1 ... B S_(j-1))",
               "meshcast-server"};
  app.get_formatter()->column_width(34);
  CommandLine result;
  std::map<std::string, std::string> values;
  auto option = [&](const std::string& key, const std::string& help) {
    return app.add_option("--" + key, values[key], help);
  };
  option("model", "mesh (.off .obj .ply .stl, prepared in memory) or .mcs stream file")->type_name("FILE");
  option("group", "multicast group, 239.255.0.1:5000 or [ff15::1]:5000")->type_name("ADDR:PORT");
  option("interface", "send on this interface (IPv4 address, name or index)")->type_name("IF");
  option("ttl", "multicast hops (default 1)")->type_name("N");
  option("loopback", "deliver to receivers on this host too (default on)")->type_name("on|off");
  option("source", "source address to send from")->type_name("IP");
  option("rate", "bits per second counting IP and UDP headers (default 10M)")
      ->check(common::rate_validator())
      ->type_name("RATE");
  option("j", "base-mesh repetitions (sub-sequences) per cycle")->type_name("J");
  option("latency", "pick the smallest j whose segment time is at most this")
      ->check(common::duration_validator())
      ->type_name("DURATION");
  option("packet-size", "largest datagram, 512..65000 bytes (default 1200)")->type_name("BYTES");
  option("quant-bits", "quantization bits per axis for mesh input, 8..24 (default 16)")->type_name("B");
  option("base-faces", "base-mesh size for mesh input (default 1000)")->type_name("N");
  option("feature-angle", "feature-edge dihedral angle for mesh input")->type_name("DEG");
  option("rebuild-tolerance",
         "for mesh input: Hausdorff distance (% of the diagonal) a simulated lossless rebuild may reach; "
         "the input vertices around larger errors stay in the base mesh (default 0.5, 0: no check)")
      ->type_name("PCT");
  option("check-rounds", "for mesh input: decompositions that check may run after the first (default 8)")
      ->type_name("N");
  option("drop", "drop this seeded fraction of datagrams before sending (demos, tests)")->type_name("P");
  option("seed", "seed of the drop pattern (default 1)")->type_name("S");
  option("cycles", "send this many cycles, then stop (default: until SIGTERM)")->type_name("N");
  option("sign-key", "sign every datagram with this Ed25519 secret key (meshcast-keygen)")->type_name("FILE");
  std::string log_level, metrics;
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (default info)")->type_name("LEVEL");
  app.add_option("--metrics", metrics, "Prometheus textfile of what each channel sent (for node_exporter), every 1 s")
      ->type_name("FILE");
  app.add_option("--config", result.config_path, "config file: top-level defaults and one [section] per channel")
      ->type_name("FILE");
  app.add_flag("--check", result.check, "check the options, config and models, print what would be sent, exit");
  if (!common::parse_or_help<ConfigError>(app, argc, argv)) {
    *exit_code = 0;
    return std::nullopt;
  }
  for (const auto& [key, value] : values) {
    if (app.count("--" + key) > 0) result.settings[key] = value;
  }
  if (app.count("--log-level") > 0) result.settings["log-level"] = log_level;
  if (app.count("--metrics") > 0) result.settings["metrics"] = metrics;
  *exit_code = 0;
  return result;
}

ServerConfig resolve_config(const CommandLine& command_line) {
  Settings file_top;
  std::vector<std::pair<std::string, Settings>> sections;
  if (!command_line.config_path.empty()) {
    std::ifstream file(command_line.config_path);
    if (!file) throw ConfigError("cannot read config file " + command_line.config_path);
    std::string text{std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
    common::drop_byte_order_mark(text);
    check_sections(text, command_line.config_path);
    std::istringstream in(text);
    std::vector<CLI::ConfigItem> items;
    try {
      items = CLI::ConfigTOML().from_config(in);
    } catch (const std::exception& e) {
      throw ConfigError("config file " + command_line.config_path + ": " + e.what());
    }
    const std::string at = "config file " + command_line.config_path + ": ";
    for (const auto& item : items) {
      if (item.name == "++" || item.name == "--") continue;  // CLI11's section markers
      const std::string key = normalize_key(item.name);
      const bool top = item.parents.empty() || (item.parents.size() == 1 && item.parents[0] == "default");
      std::string section;
      for (const auto& p : item.parents) section += (section.empty() ? "" : ".") + p;
      const std::string where = at + (top ? "" : "[" + section + "] ");
      // CLI11 joins a key repeated on the next line into one item; spelt the other way, or
      // further down, it is an item of its own. Every option takes one value.
      if (item.inputs.size() > 1) throw ConfigError(where + key + ": given more than once (it takes one value)");
      const std::string value = item.inputs.empty() ? std::string() : item.inputs.front();
      Settings* settings = &file_top;
      if (top) {
        if (!channel_keys().count(key) && std::find(std::begin(kProcessKeys), std::end(kProcessKeys), key) ==
                                              std::end(kProcessKeys))
          throw ConfigError(at + "unknown option '" + key + "'");
      } else {
        auto it = std::find_if(sections.begin(), sections.end(), [&](const auto& s) { return s.first == section; });
        if (it == sections.end()) it = sections.insert(sections.end(), {section, {}});
        settings = &it->second;
      }
      if (!settings->emplace(key, value).second)
        throw ConfigError(where + key + ": given more than once (it takes one value)");
    }
  }
  auto merged = [&](const Settings& section) {
    Settings s = file_top;
    for (const auto& [k, v] : command_line.settings) s[k] = v;
    for (const auto& [k, v] : section) s[k] = v;
    return s;
  };

  ServerConfig config;
  Settings top = merged({});
  if (auto it = top.find("log-level"); it != top.end()) {
    if (!common::is_log_level(it->second)) throw ConfigError("unknown log level: " + it->second);
    config.log_level = it->second;
  }
  if (auto it = top.find("metrics"); it != top.end()) {
    if (const auto why = common::unwritable_file(it->second); !why.empty())
      throw ConfigError("metrics file " + it->second + ": " + why);
    config.metrics_path = it->second;
  }
  // The process's own settings, not a channel's.
  const auto drop_process_keys = [](Settings& s) {
    for (const char* key : kProcessKeys) s.erase(key);
  };
  drop_process_keys(top);
  // A file's top level is every channel's default, so its mesh keys may be meant for others.
  auto mesh_options_given = [&](const Settings& section) {
    std::vector<std::string> given;
    for (const char* key : kMeshKeys) {
      if (section.count(key) || command_line.settings.count(key) || (sections.empty() && file_top.count(key)))
        given.push_back(std::string("--") + key);
    }
    return given;
  };
  if (sections.empty()) {
    config.channels.push_back(make_channel("main", top));
    config.channels.back().mesh_options_given = mesh_options_given({});
  } else {
    for (const auto& [name, section] : sections) {
      for (const char* key : kProcessKeys)
        if (section.count(key)) throw ConfigError("channel [" + name + "]: " + key + " belongs at the top level");
      Settings s = merged(section);
      drop_process_keys(s);
      config.channels.push_back(make_channel(name, s));
      config.channels.back().mesh_options_given = mesh_options_given(section);
    }
  }
  for (std::size_t a = 0; a < config.channels.size(); ++a) {
    for (std::size_t b = a + 1; b < config.channels.size(); ++b) {
      const auto& ga = config.channels[a].group;
      const auto& gb = config.channels[b].group;
      if (ga.address == gb.address && ga.port == gb.port) {
        throw ConfigError("channels [" + config.channels[a].name + "] and [" + config.channels[b].name +
                          "] both send to " + ga.to_string());
      }
    }
  }
  return config;
}

}  // namespace meshcast::server
