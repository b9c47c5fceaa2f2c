// Guards meshcast-server's options: command line and config-file sections, their
// precedence, and the one-line errors for bad values (which the daemon turns into exit 2).
#include "server/server_config.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

using namespace meshcast::server;
using namespace std::chrono_literals;

namespace {

CommandLine parse(std::vector<std::string> args) {
  args.insert(args.begin(), "meshcast-server");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  int exit_code = -1;
  auto result = parse_command_line(static_cast<int>(argv.size()), argv.data(), &exit_code);
  EXPECT_TRUE(result);
  return result ? *result : CommandLine{};
}

std::string config_file(const std::string& text) {
  static int n = 0;
  const auto path = std::filesystem::temp_directory_path() /
                    ("meshcast-config-test-" + std::to_string(getpid()) + "-" + std::to_string(n++) + ".conf");
  std::ofstream(path) << text;
  return path.string();
}

std::string error_of(const std::vector<std::string>& args) {
  try {
    resolve_config(parse(args));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ServerConfigTest, CommandLineMakesOneChannel) {
  const auto config = resolve_config(parse({"--model", "m.mcs", "--group", "239.255.0.9:6000", "--rate", "2.5M",
                                            "--latency", "250ms", "--ttl", "4", "--loopback", "off", "--packet-size",
                                            "1400", "--quant-bits", "12", "--drop", "0.25", "--seed", "42", "--cycles",
                                            "3", "--interface", "127.0.0.1", "--log-level", "debug"}));
  ASSERT_EQ(config.channels.size(), 1u);
  const auto& c = config.channels[0];
  EXPECT_EQ(config.log_level, "debug");
  EXPECT_EQ(c.model, "m.mcs");
  EXPECT_EQ(c.group.to_string(), "239.255.0.9:6000");
  EXPECT_EQ(c.rate_bps, 2'500'000u);
  EXPECT_EQ(c.latency, 250ms);
  EXPECT_EQ(c.j, 0u);
  EXPECT_EQ(c.sender.ttl, 4);
  EXPECT_FALSE(c.sender.loopback);
  EXPECT_EQ(c.sender.interface, "127.0.0.1");
  EXPECT_EQ(c.packet_size, 1400u);
  EXPECT_EQ(c.quant_bits, 12);
  EXPECT_DOUBLE_EQ(c.drop, 0.25);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.cycles, 3u);
}

TEST(ServerConfigTest, DefaultsFollowTheIssue) {
  const auto c = resolve_config(parse({"--model", "m.mcs", "--group", "[ff15::1]:5000"})).channels.at(0);
  EXPECT_EQ(c.sender.ttl, 1);
  EXPECT_TRUE(c.sender.loopback);
  EXPECT_EQ(c.packet_size, 1200u);
  EXPECT_EQ(c.quant_bits, 16);
  EXPECT_EQ(c.rate_bps, 10'000'000u);
  EXPECT_EQ(c.cycles, 0u);  // until SIGTERM
  EXPECT_DOUBLE_EQ(c.check.tolerance, 0.005);
  EXPECT_EQ(c.check.max_rounds, 8);
  EXPECT_TRUE(c.group.address.is_v6());
}

TEST(ServerConfigTest, SectionsAreChannelsAndWinOverTheCommandLineAndTheTopLevel) {
  const auto path = config_file(
      "# comment\nrate = 1M\nttl = 3\nlog_level = warn\n"
      "[east]\nmodel = \"a.mcs\"\ngroup = \"239.255.1.1:5000\"\nrate = \"7M\"\nj = 4\n"
      "[west]\nmodel = b.off\ngroup = \"[ff15::2]:5001\"\npacket_size = 9000\nlatency = 2s\n");
  const auto config = resolve_config(parse({"--config", path, "--ttl", "5", "--interface", "127.0.0.1"}));
  ASSERT_EQ(config.channels.size(), 2u);
  EXPECT_EQ(config.log_level, "warn");
  const auto& east = config.channels[0];
  const auto& west = config.channels[1];
  EXPECT_EQ(east.name, "east");
  EXPECT_EQ(east.rate_bps, 7'000'000u);  // section
  EXPECT_EQ(west.rate_bps, 1'000'000u);  // file top level
  EXPECT_EQ(east.sender.ttl, 5);         // command line over the file's top level
  EXPECT_EQ(west.sender.interface, "127.0.0.1");
  EXPECT_EQ(east.j, 4u);
  EXPECT_EQ(west.latency, 2s);
  EXPECT_EQ(west.packet_size, 9000u);
  EXPECT_EQ(west.model, "b.off");
  const auto checked = resolve_config(parse({"--model", "m.off", "--group", "239.255.0.1:5000", "--rebuild-tolerance",
                                             "1.5", "--check-rounds", "2"}))
                           .channels.at(0);
  EXPECT_DOUBLE_EQ(checked.check.tolerance, 0.015);
  EXPECT_EQ(checked.check.max_rounds, 2);
  std::filesystem::remove(path);
}

// The mesh options a channel was given in particular, for the warning a stream file model
// earns: its section's and the command line's, and a config's top level only without sections.
TEST(ServerConfigTest, EachChannelKnowsTheMeshOptionsItWasGiven) {
  using Given = std::vector<std::string>;
  const auto sectioned = config_file(
      "quant_bits = 12\ngroup = \"239.255.1.1:5000\"\n"
      "[a]\nmodel = \"a.mcs\"\nbase-faces = 500\n[b]\nmodel = \"b.mcs\"\ngroup = \"239.255.1.2:5000\"\n");
  const auto config = resolve_config(parse({"--config", sectioned, "--check-rounds", "2"}));
  ASSERT_EQ(config.channels.size(), 2u);
  EXPECT_EQ(config.channels[0].mesh_options_given, (Given{"--base-faces", "--check-rounds"}));
  EXPECT_EQ(config.channels[1].mesh_options_given, (Given{"--check-rounds"}));
  const auto flat = config_file("quant_bits = 12\nmodel = \"a.mcs\"\ngroup = \"239.255.1.1:5000\"\n");
  EXPECT_EQ(resolve_config(parse({"--config", flat})).channels.at(0).mesh_options_given, (Given{"--quant-bits"}));
  EXPECT_EQ(resolve_config(parse({"--model", "m.mcs", "--group", "239.255.0.1:5000", "--feature-angle", "30",
                                  "--rebuild-tolerance", "0"}))
                .channels.at(0)
                .mesh_options_given,
            (Given{"--feature-angle", "--rebuild-tolerance"}));
  const auto plain = resolve_config(parse({"--model", "m.mcs", "--group", "239.255.0.1:5000"}));
  EXPECT_TRUE(plain.channels.at(0).mesh_options_given.empty());
  std::filesystem::remove(sectioned);
  std::filesystem::remove(flat);
}

TEST(ServerConfigTest, BadValuesAreOneLineErrors) {
  const std::vector<std::string> base{"--model", "m.mcs", "--group", "239.255.0.1:5000"};
  auto with = [&](std::vector<std::string> extra) {
    auto args = base;
    args.insert(args.end(), extra.begin(), extra.end());
    return error_of(args);
  };
  EXPECT_EQ(with({}), "");
  EXPECT_NE(with({"--rate", "0"}).find("above 0"), std::string::npos);
  EXPECT_NE(with({"--packet-size", "511"}).find("512..65000"), std::string::npos);
  EXPECT_NE(with({"--packet-size", "65001"}).find("512..65000"), std::string::npos);
  EXPECT_NE(with({"--quant-bits", "30"}).find("8..24"), std::string::npos);
  EXPECT_NE(with({"--j", "0"}).find("j must"), std::string::npos);
  EXPECT_NE(with({"--j", "2", "--latency", "1s"}).find("not both"), std::string::npos);
  EXPECT_NE(with({"--drop", "1"}).find("drop"), std::string::npos);
  EXPECT_NE(with({"--ttl", "300"}).find("ttl"), std::string::npos);
  EXPECT_NE(with({"--cycles", "0"}).find("cycles must"), std::string::npos);
  EXPECT_NE(with({"--cycles", "two"}).find("cycles must"), std::string::npos);
  EXPECT_NE(with({"--loopback", "maybe"}).find("loopback"), std::string::npos);
  EXPECT_EQ(with({"--loopback", "OFF"}), "");  // on/off, yes/no, true/false in any case
  EXPECT_EQ(with({"--source", "127.0.0.1"}), "");
  EXPECT_EQ(with({"--source", "::1"}), "source ::1 is not of the group's family (239.255.0.1:5000)");
  EXPECT_EQ(with({"--source", "here"}), "not a source address: here");
  EXPECT_NE(with({"--rebuild-tolerance", "-1"}).find("rebuild tolerance"), std::string::npos);
  EXPECT_NE(with({"--rebuild-tolerance", "much"}).find("rebuild tolerance"), std::string::npos);
  EXPECT_NE(with({"--check-rounds", "65"}).find("check rounds"), std::string::npos);
  EXPECT_EQ(with({"--base-faces", "3"}), "base faces must be a whole number >= 4: 3");  // as meshcast-prep says
  EXPECT_EQ(with({"--base-faces", "4"}), "");
  EXPECT_NE(with({"--log-level", "loud"}).find("log level"), std::string::npos);
  EXPECT_NE(error_of({"--group", "239.255.0.1:5000"}).find("no model"), std::string::npos);
  EXPECT_NE(error_of({"--model", "m.mcs"}).find("no group"), std::string::npos);
  EXPECT_NE(error_of({"--model", "m.mcs", "--group", "192.168.1.1:5000"}).find("not a multicast"), std::string::npos);
  for (const auto& e : {with({"--rate", "0"}), with({"--j", "0"})}) EXPECT_EQ(e.find('\n'), std::string::npos);

  const auto unknown = config_file("[a]\nmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\nspeed = 5\n");
  EXPECT_NE(error_of({"--config", unknown}).find("channel [a]: unknown option 'speed'"), std::string::npos);
  const auto twice = config_file("[a]\nmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\n"
                                 "[b]\nmodel = n.mcs\ngroup = \"239.255.0.1:5000\"\n");
  EXPECT_NE(error_of({"--config", twice}).find("both send to"), std::string::npos);
  EXPECT_NE(error_of({"--config", "/nonexistent/meshcast.conf"}).find("cannot read config"), std::string::npos);
  std::filesystem::remove(unknown);
  std::filesystem::remove(twice);
}

// A section given twice was merged into one channel (the second's keys winning), and "[]" was
// skipped (its keys went to the section before it, or to the top level): both are errors, on
// their line. A second [default] is the top level again, as CLI11 takes it.
// A key given twice, in any spelling, and a key no option takes, are errors of the file, not
// of the channel the top level is merged into ("channel [a]: not a bit rate: 1M,2M").
TEST(ServerConfigTest, AKeyTwiceOrUnknownIsTheFilesError) {
  const std::string channel = "[a]\nmodel = \"a.mcs\"\ngroup = \"239.255.1.1:5000\"\n";
  const struct {
    std::string text, error;
  } cases[] = {
      {"rate = 1M\nrate = 2M\n" + channel, "rate: given more than once (it takes one value)"},
      {"packet_size = 600\nttl = 2\npacket-size = 1100\n" + channel,
       "packet-size: given more than once (it takes one value)"},
      {"foo = 1\n" + channel, "unknown option 'foo'"},
      {channel + "packet_size = 600\npacket-size = 1100\n",
       "[a] packet-size: given more than once (it takes one value)"},
      {"model = \"a.mcs\"\ngroup = \"239.255.1.1:5000\"\nrate = 1M\nttl = 2\nrate = 2M\n",
       "rate: given more than once (it takes one value)"},
  };
  for (const auto& c : cases) {
    const auto path = config_file(c.text);
    EXPECT_EQ(error_of({"--config", path}), "config file " + path + ": " + c.error) << c.text;
    std::filesystem::remove(path);
  }
}

TEST(ServerConfigTest, ASectionTwiceOrWithoutANameIsAnErrorOnItsLine) {
  const std::string one = "model = a.mcs\ngroup = \"239.255.0.1:5000\"\n";
  const std::string two = "model = b.mcs\ngroup = \"239.255.0.2:5000\"\n";
  const auto twice = config_file("rate = 1M\n[one]\n" + one + "[two]\n" + two + "[one]\nrate = 2M\n");
  EXPECT_EQ(error_of({"--config", twice}),
            "config file " + twice + ", line 8: a second [one] (the first is at line 2; one section per channel)");
  const auto tables = config_file("[[one]]\n" + one + "\n  [[one]]  \r\n" + two);
  EXPECT_EQ(error_of({"--config", tables}),
            "config file " + tables + ", line 5: a second [[one]] (the first is at line 1; one section per channel)");
  for (const std::string unnamed : {"[]", "[ ]", "[[]]"}) {
    const auto after = config_file("[one]\n" + one + unnamed + "\n" + two);
    EXPECT_EQ(error_of({"--config", after}), "config file " + after + ", line 4: an empty section name " + unnamed);
    const auto first = config_file(unnamed + "\n" + two);
    EXPECT_EQ(error_of({"--config", first}), "config file " + first + ", line 1: an empty section name " + unnamed);
    std::filesystem::remove(after);
    std::filesystem::remove(first);
  }
  const auto top_again = config_file("[default]\nrate = 1M\n[one]\n" + one + "[default]\nttl = 2\n[two]\n" + two);
  const auto config = resolve_config(parse({"--config", top_again}));
  ASSERT_EQ(config.channels.size(), 2u);
  EXPECT_EQ(config.channels[1].sender.ttl, 2);
  EXPECT_EQ(config.channels[1].rate_bps, 1'000'000u);
  for (const auto& path : {twice, tables, top_again}) std::filesystem::remove(path);
}

// A UTF-8 byte-order mark, which some editors write at the start, is not part of the first key
// (it was "unknown option '\ufeffmodel'") nor of the first section.
TEST(ServerConfigTest, AByteOrderMarkIsSkipped) {
  const auto top = config_file("\xEF\xBB\xBFmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\n");
  EXPECT_EQ(resolve_config(parse({"--config", top})).channels.at(0).model, "m.mcs");
  const auto section = config_file("\xEF\xBB\xBF[a]\nmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\n");
  EXPECT_EQ(resolve_config(parse({"--config", section})).channels.at(0).name, "a");
  std::filesystem::remove(top);
  std::filesystem::remove(section);
}

// --metrics belongs to the process, as --log-level does: the top level, or the command line.
TEST(ServerConfigTest, MetricsBelongsToTheProcessAndMustBeWritable) {
  const auto metrics = (std::filesystem::temp_directory_path() / "meshcast-server-test.prom").string();
  const auto top = config_file("metrics = \"" + metrics + "\"\n[a]\nmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\n");
  EXPECT_EQ(resolve_config(parse({"--config", top})).metrics_path, metrics);
  const auto given = parse({"--model", "m.mcs", "--group", "239.255.0.1:5000", "--metrics", metrics});
  EXPECT_EQ(resolve_config(given).metrics_path, metrics);
  EXPECT_TRUE(resolve_config(parse({"--model", "m.mcs", "--group", "239.255.0.1:5000"})).metrics_path.empty());
  const auto in_section = config_file("[a]\nmodel = m.mcs\ngroup = \"239.255.0.1:5000\"\nmetrics = x.prom\n");
  EXPECT_EQ(error_of({"--config", in_section}), "channel [a]: metrics belongs at the top level");
  EXPECT_EQ(error_of({"--model", "m.mcs", "--group", "239.255.0.1:5000", "--metrics", "/nonexistent/x.prom"}),
            "metrics file /nonexistent/x.prom: no such folder: /nonexistent");
  std::filesystem::remove(top);
  std::filesystem::remove(in_section);
}

TEST(ServerConfigTest, UnknownOptionsAndHelp) {
  const char* bad[] = {"meshcast-server", "--frobnicate"};
  int exit_code = -1;
  EXPECT_THROW(parse_command_line(2, bad, &exit_code), ConfigError);
  const char* help[] = {"meshcast-server", "--help"};
  testing::internal::CaptureStdout();
  EXPECT_FALSE(parse_command_line(2, help, &exit_code));
  const auto text = testing::internal::GetCapturedStdout();
  EXPECT_EQ(exit_code, 0);
  for (const char* option : {"--group", "--interface", "--ttl", "--loopback", "--source", "--rate", "--j", "--latency",
                             "--packet-size", "--quant-bits", "--drop", "--seed", "--log-level", "--config"}) {
    EXPECT_NE(text.find(option), std::string::npos) << option;
  }
}
