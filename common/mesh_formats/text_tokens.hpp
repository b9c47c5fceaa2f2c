// Splitting text into lines and tokens, and reading numbers from tokens, for the text formats.
#pragma once

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

namespace meshcast::geometry::text {

inline std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// The text without the UTF-8 byte order mark an editor may have put first.
inline std::string_view without_byte_order_mark(std::string_view text) {
  return text.starts_with("\xEF\xBB\xBF") ? text.substr(3) : text;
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

// Whitespace-separated tokens of a line, up to a `comment` character (none: '\0'), into *out
// (cleared first; a reader reuses one vector for every line rather than allocate one a line).
inline void split_tokens(std::string_view line, char comment, std::vector<std::string_view>* out) {
  out->clear();
  std::size_t i = 0;
  // The C locale's white space, without a call per character.
  auto space = [&](std::size_t k) { return line[k] == ' ' || (line[k] >= '\t' && line[k] <= '\r'); };
  while (i < line.size()) {
    while (i < line.size() && space(i)) ++i;
    if (i >= line.size() || (comment && line[i] == comment)) break;
    std::size_t j = i;
    while (j < line.size() && !space(j) && !(comment && line[j] == comment)) ++j;
    out->push_back(line.substr(i, j - i));
    i = j;
  }
}

inline std::vector<std::string_view> tokens(std::string_view line, char comment = '#') {
  std::vector<std::string_view> out;
  split_tokens(line, comment, &out);
  return out;
}

// The whitespace-separated tokens of a text, one at a time across its lines (no comments):
// PLY's and STL's text bodies.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : text_(text), lines_(text) {}
  bool next(std::string_view* out) {
    while (next_ == toks_.size()) {
      std::string_view line;
      if (!lines_.next(&line)) return false;
      split_tokens(line, '\0', &toks_);
      next_ = 0;
      line_end_ = static_cast<std::size_t>(line.data() + line.size() - text_.data());
    }
    *out = toks_[next_++];
    return true;
  }
  void skip_line() { next_ = toks_.size(); }  // the rest of the line of the last token
  std::size_t line() const { return lines_.number(); }
  // Where the next token starts (or the end of the last line read).
  std::size_t position() const {
    if (next_ < toks_.size()) return static_cast<std::size_t>(toks_[next_].data() - text_.data());
    return std::min(line_end_, text_.size());
  }

 private:
  std::string_view text_;
  Lines lines_;
  std::vector<std::string_view> toks_;
  std::size_t next_ = 0, line_end_ = 0;
};

// The whole token must be the number ("1.5e3", "-2", "+7", "nan", "inf"; no hex), rounded
// once to T (a coordinate read as float is exactly what strtof gives). A real number beyond
// T's range is what strtof or strtod make of it, 0 or ±inf, as OpenMesh's readers read it:
// from_chars refuses it, and "1e-50" was once "not three numbers".
template <typename T>
bool parse(std::string_view token, T* value) {
  if (!token.empty() && token[0] == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  if (end != token.data() + token.size()) return false;
  if constexpr (std::is_floating_point_v<T>) {
    if (ec == std::errc::result_out_of_range) {
      const std::string text(token);  // NUL-terminated for the C reader
      *value = std::is_same_v<T, float> ? T(std::strtof(text.c_str(), nullptr)) : T(std::strtod(text.c_str(), nullptr));
      return true;
    }
  }
  return ec == std::errc{};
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
