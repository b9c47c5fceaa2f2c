// Parsers for the quantities on command lines and in config files: bit rates
// ("10M" bits/s, decimal), durations ("500ms", "2s") and byte sizes ("64M" = 64 MiB).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace meshcast::common {

// Bits per second: "10M", "1.5G", "500k", "2000000", optionally followed by
// "bps", "bit/s" or "b/s". Suffixes are decimal (k = 1000). nullopt if malformed.
std::optional<std::uint64_t> parse_rate(std::string_view text);

// "500ms", "2s", "1.5s", "100us", "2m", "1h"; a plain number is seconds.
std::optional<std::chrono::microseconds> parse_duration(std::string_view text);

// Bytes: "1200", "64k", "64M", "1G" (binary: k = 1024), optionally "KiB", "MB", "B".
std::optional<std::uint64_t> parse_size(std::string_view text);

// "10 Mbit/s", "1.23 Gbit/s": a rate for log lines.
std::string format_rate(double bits_per_second);

}  // namespace meshcast::common
