// What every meshcast tool does at its edges, in one place: the command line parsed, the log
// level checked, and an exception that escapes the tool's work turned into one line on stderr
// and an exit code. Never an abort: meshcast-prep and meshcast-compare used to die with
// "terminate called" (exit 134) when memory ran out.
#pragma once

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "common/logging.hpp"
#include "common/version.hpp"

namespace meshcast::common {

// Exit codes shared by the tools: 0 done, 1 a fatal run-time error, 2 bad usage or bad input.
constexpr int kExitFatal = 1;
constexpr int kExitUsage = 2;

// The UTF-8 byte order mark some editors write first: CLI11 reads it into the first key
// ("unknown option '\ufeffmodel'") or past the first [section].
inline void drop_byte_order_mark(std::string& text) {
  if (text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);
}

// CLI11's TOML reader, with keys spelt either way (snapshot_every = snapshot-every), as
// meshcast-server's own reader takes them, and a byte order mark that an editor put first skipped.
class ConfigKeysEitherWay : public CLI::ConfigTOML {
 public:
  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override {
    std::string text{std::istreambuf_iterator<char>(input), std::istreambuf_iterator<char>()};
    drop_byte_order_mark(text);
    std::istringstream rest(text);
    std::vector<CLI::ConfigItem> items;
    for (auto& item : CLI::ConfigTOML::from_config(rest)) {
      std::replace(item.name.begin(), item.name.end(), '_', '-');
      // CLI11 takes "--timeout = 5s" for "timeout": so must the test for a key given twice.
      item.name.erase(0, item.name.find_first_not_of('-'));
      // A key given again, spelt the other way or further down, joins the first: CLI11 would
      // quietly keep the first value; joined, an option of one value says it was given twice.
      const auto same = std::find_if(items.begin(), items.end(), [&](const CLI::ConfigItem& earlier) {
        return earlier.name == item.name && earlier.parents == item.parents;
      });
      if (same == items.end()) {
        items.push_back(std::move(item));
      } else {
        same->inputs.insert(same->inputs.end(), item.inputs.begin(), item.inputs.end());
      }
    }
    return items;
  }
};

// --config FILE: options from a TOML or INI file, keys as the long options. A key the tool
// does not know is an error there as on the command line, so that a typo in a config file
// does not pass unnoticed (CLI11 ignores such keys by default).
inline void add_config_option(CLI::App& app) {
  app.set_config("--config", "", "read options from this file (TOML or INI: key = value, keys as the long options)")
      ->type_name("FILE");
  app.config_formatter(std::make_shared<ConfigKeysEitherWay>());
  app.allow_config_extras(CLI::config_extras_mode::error);
}

// CLI11's words for a key or [section] of a config file that no option takes ("INI was not
// able to parse KEY", "SECTION.++"), in the tools' words; any other message as it is.
inline std::string config_error_message(const std::string& what) {
  const std::string prefix = "INI was not able to parse ", section = ".++";
  if (what.rfind(prefix, 0) != 0) return what;
  std::string key = what.substr(prefix.size());
  if (key.size() > section.size() && key.compare(key.size() - section.size(), section.size(), section) == 0)
    return "--config: no section [" + key.substr(0, key.size() - section.size()) + "] here: the options go at the top";
  return "--config: unknown option '" + key + "'";
}

// CLI11's words for an option given twice ("--out: At Most 1 required but received 2", on the
// command line or as a repeated key of a config file), in the tools' words; any other as it is.
inline std::string option_error_message(const std::string& what) {
  const std::string twice = ": At Most 1 required but received ";
  const auto at = what.find(twice);
  if (at == std::string::npos) return what;
  return what.substr(0, at) + ": given more than once (it takes one value)";
}

// The tool's name as it was called: argv[0] without its folder.
inline std::string tool_name(const char* argv0) {
  const std::string path = argv0 != nullptr ? argv0 : "meshcast";
  return path.substr(path.find_last_of('/') + 1);
}

// CLI11's message for the arguments no option took, in the order given (its own joins them
// backwards: "--port 5" is "5 --port").
inline std::string unexpected_arguments(const CLI::App& app) {
  auto unknown = app.remaining();
  std::reverse(unknown.begin(), unknown.end());
  return CLI::ExtrasError(unknown).what();
}

// Parses argv into `app`; false once --help has printed the help or --version the version
// (the tool then exits 0). A bad option throws Error with CLI11's one-line message.
template <typename Error>
bool parse_or_help(CLI::App& app, int argc, const char* const* argv) {
  app.set_version_flag("--version", version_line(tool_name(argc > 0 ? argv[0] : nullptr)),
                       "print the version (and the wire protocol's) and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return false;
  } catch (const CLI::CallForVersion& e) {
    std::cout << e.what() << '\n';
    return false;
  } catch (const CLI::ConfigError& e) {
    throw Error(config_error_message(e.what()));
  } catch (const CLI::ExtrasError&) {
    throw Error(unexpected_arguments(app));
  } catch (const CLI::RequiredError& e) {
    // CLI11 checks the required options before the unknown ones: "--grup x" would say
    // "--group is required" and not name the typo.
    if (!app.get_allow_extras() && app.remaining_size() > 0) throw Error(unexpected_arguments(app));
    throw Error(option_error_message(e.what()));
  } catch (const CLI::ParseError& e) {
    throw Error(option_error_message(e.what()));
  }
  return true;
}

// Runs work(), a tool's body, and returns its exit code. An exception of one of the Usage
// types is the user's to fix: "tool: what", exit 2. Any other: "tool: fatal: what", exit 1.
template <typename... Usage, typename Work>
int run_tool(const char* tool, Work&& work) {
  try {
    return work();
  } catch (const std::exception& e) {
    const bool usage = (false || ... || (dynamic_cast<const Usage*>(&e) != nullptr));
    std::fprintf(stderr, usage ? "%s: %s\n" : "%s: fatal: %s\n", tool, e.what());
    return usage ? kExitUsage : kExitFatal;
  }
}

inline CLI::Validator log_level_validator() {
  return CLI::Validator(
      [](std::string& level) { return is_log_level(level) ? std::string{} : "unknown log level: " + level; }, "");
}

}  // namespace meshcast::common
