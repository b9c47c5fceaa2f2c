// Splitting text into lines and tokens, and reading numbers from tokens, for the text formats.
#pragma once

#include <cctype>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace meshcast::geometry::text {

inline std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The lines of a text, one at a time, as views into it.
class Lines {
 public:
  explicit Lines(std::string_view text) : rest_(text) {}
  bool next(std::string_view* line) {
    if (rest_.empty()) return false;
    const std::size_t end = rest_.find('\n');
    *line = rest_.substr(0, end);
    rest_ = end == std::string_view::npos ? std::string_view{} : rest_.substr(end + 1);
    ++number_;
    return true;
  }
  std::size_t number() const { return number_; }  // of the last line returned, from 1

 private:
  std::string_view rest_;
  std::size_t number_ = 0;
};

// Whitespace-separated tokens of a line, up to a `comment` character (none: '\0').
inline std::vector<std::string_view> tokens(std::string_view line, char comment = '#') {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  auto space = [&](std::size_t k) { return std::isspace(static_cast<unsigned char>(line[k])) != 0; };
  while (i < line.size()) {
    while (i < line.size() && space(i)) ++i;
    if (i >= line.size() || (comment && line[i] == comment)) break;
    std::size_t j = i;
    while (j < line.size() && !space(j) && !(comment && line[j] == comment)) ++j;
    out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// The whole token must be the number ("1.5e3", "-2", "+7", "nan", "inf"; no hex), rounded
// once to T (a coordinate read as float is exactly what strtof gives).
template <typename T>
bool parse(std::string_view token, T* value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc{} && end == token.data() + token.size() && !token.empty();
}

// Three coordinates, each read as a float as OpenMesh's readers did (common/mesh_io says why).
template <typename Point>
bool parse_point(std::string_view x, std::string_view y, std::string_view z, Point* p) {
  float c[3];
  if (!parse(x, &c[0]) || !parse(y, &c[1]) || !parse(z, &c[2])) return false;
  *p = Point(c[0], c[1], c[2]);
  return true;
}

}  // namespace meshcast::geometry::text
