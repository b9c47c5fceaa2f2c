#include "common/units.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace meshcast::common {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  }
  return true;
}

// A non-negative finite number at the front of `text`; the rest is left in `text`.
std::optional<double> take_number(std::string_view& text) {
  text = trim(text);
  if (text.empty() || text.front() == '-' || text.front() == '+') return std::nullopt;
  double value = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::fixed);
  if (ec != std::errc{} || !std::isfinite(value) || value < 0) return std::nullopt;
  text.remove_prefix(static_cast<std::size_t>(end - text.data()));
  text = trim(text);
  return value;
}

std::optional<std::uint64_t> to_u64(double value) {
  // 2^64 is not representable as uint64; stay clear of it.
  if (!(value < 18446744073709549568.0)) return std::nullopt;
  return static_cast<std::uint64_t>(std::round(value));
}

// The multiplier of a leading k/M/G/T prefix letter (consumed), or 1 if there is none.
double prefix(std::string_view& unit, double base) {
  if (unit.empty()) return 1.0;
  double scale = 1;
  switch (unit.front()) {
    case 'k': case 'K': scale = base; break;
    case 'M': scale = base * base; break;
    case 'G': case 'g': scale = base * base * base; break;
    case 'T': case 't': scale = base * base * base * base; break;
    case 'm': scale = base * base; break;  // "10m" rates and sizes: nobody means milli here
    default: return 1.0;
  }
  unit.remove_prefix(1);
  return scale;
}

}  // namespace

std::optional<std::uint64_t> parse_rate(std::string_view text) {
  auto value = take_number(text);
  if (!value) return std::nullopt;
  double scale = prefix(text, 1000.0);
  static constexpr std::array<std::string_view, 6> units{"", "bps", "bit/s", "b/s", "bit", "b"};
  for (auto unit : units) {
    if (iequals(text, unit)) return to_u64(*value * scale);
  }
  return std::nullopt;
}

std::optional<std::chrono::microseconds> parse_duration(std::string_view text) {
  auto value = take_number(text);
  if (!value) return std::nullopt;
  struct Unit {
    std::string_view name;
    double us;
  };
  static constexpr std::array<Unit, 12> units{{{"", 1e6}, {"s", 1e6}, {"sec", 1e6}, {"ms", 1e3}, {"us", 1},
                                               {"µs", 1}, {"m", 60e6}, {"min", 60e6}, {"h", 3600e6},
                                               {"ns", 1e-3}, {"seconds", 1e6}, {"msec", 1e3}}};
  for (const auto& unit : units) {
    if (text == unit.name) {
      double us = *value * unit.us;
      if (!(us < 9.2e18)) return std::nullopt;
      return std::chrono::microseconds(static_cast<std::int64_t>(std::llround(us)));
    }
  }
  return std::nullopt;
}

std::optional<std::uint64_t> parse_size(std::string_view text) {
  auto value = take_number(text);
  if (!value) return std::nullopt;
  double scale = prefix(text, 1024.0);
  if (scale != 1.0 && !text.empty() && (text.front() == 'i' || text.front() == 'I')) text.remove_prefix(1);
  if (!text.empty() && !iequals(text, "b")) return std::nullopt;
  return to_u64(*value * scale);
}

std::string format_rate(double bits_per_second) {
  static constexpr std::array<const char*, 4> names{"bit/s", "kbit/s", "Mbit/s", "Gbit/s"};
  std::size_t i = 0;
  while (i + 1 < names.size() && bits_per_second >= 1000.0) {
    bits_per_second /= 1000.0;
    ++i;
  }
  std::array<char, 48> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.3g %s", bits_per_second, names[i]);
  return buffer.data();
}

}  // namespace meshcast::common
