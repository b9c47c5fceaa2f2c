// STL, binary (80-byte header, a count, 50 bytes a triangle) or text ("solid ... facet
// normal ... outer loop, vertex x y z three times, endloop endfacet ... endsolid", one solid
// or several). STL
// repeats a corner in every triangle that has it: corners at the same position become one vertex.
#include <array>
#include <bit>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "common/mesh_formats/polygon_soup.hpp"
#include "common/mesh_formats/text_tokens.hpp"

namespace meshcast::geometry {

namespace {

// Gives each distinct position one index, in order of first appearance. An open-addressing
// table of indices into the soup's points, at most half full: std::unordered_map's node per
// vertex took a third of the time to read a 1.66M-vertex STL. Positions are compared bit for
// bit, -0 as 0. The hash is seeded at random, so that no file can be made to collide in it
// (the order of the vertices does not depend on it).
class Welder {
 public:
  explicit Welder(PolygonSoup* soup) : soup_(soup), seed_(random_seed()), slots_(1024, kEmpty) {}
  std::int64_t index(const Point& p) {
    if (2 * (soup_->points.size() + 1) > slots_.size()) grow();
    const Bits bits = bits_of(p);
    std::size_t s = slot_of(bits);
    for (; slots_[s] != kEmpty; s = (s + 1) & (slots_.size() - 1))
      if (bits_of(soup_->points[static_cast<std::size_t>(slots_[s])]) == bits) return slots_[s];
    slots_[s] = static_cast<std::int64_t>(soup_->points.size());
    soup_->points.push_back(p);
    return slots_[s];
  }

 private:
  using Bits = std::array<std::uint64_t, 3>;
  static constexpr std::int64_t kEmpty = -1;
  static Bits bits_of(const Point& p) {
    return {std::bit_cast<std::uint64_t>(p[0] + 0.0), std::bit_cast<std::uint64_t>(p[1] + 0.0),
            std::bit_cast<std::uint64_t>(p[2] + 0.0)};
  }
  static std::uint64_t random_seed() {
    std::random_device device;
    return (std::uint64_t{device()} << 32) | device();
  }
  std::size_t slot_of(const Bits& bits) const {
    std::uint64_t h = seed_;
    for (auto b : bits) h = (h ^ b) * 0x9E3779B97F4A7C15ull;
    // splitmix64's finish: a float's 29 low mantissa bits are 0 in a double, and so are h's.
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    return static_cast<std::size_t>(h ^ (h >> 31)) & (slots_.size() - 1);
  }
  void grow() {
    slots_.assign(2 * slots_.size(), kEmpty);
    for (std::size_t i = 0; i < soup_->points.size(); ++i) {
      std::size_t s = slot_of(bits_of(soup_->points[i]));
      while (slots_[s] != kEmpty) s = (s + 1) & (slots_.size() - 1);
      slots_[s] = static_cast<std::int64_t>(i);
    }
  }
  PolygonSoup* soup_;
  std::uint64_t seed_;
  std::vector<std::int64_t> slots_;  // a power of two of them
};

float float_at(std::string_view bytes, std::size_t offset) {
  static_assert(std::endian::native == std::endian::little, "STL is little-endian");
  float f;
  std::memcpy(&f, bytes.data() + offset, sizeof f);
  return f;
}

std::string read_binary(std::string_view bytes, PolygonSoup* soup) {
  std::uint32_t count;
  std::memcpy(&count, bytes.data() + 80, sizeof count);
  const std::uint64_t expected = 84 + 50 * std::uint64_t{count};
  if (bytes.size() < expected)
    return "binary STL declares " + std::to_string(count) + " triangles in " + std::to_string(expected) +
           " bytes, but the file has " + std::to_string(bytes.size()) + " (truncated)";
  // Room for more whole triangles than declared: reading the count alone would quietly leave
  // some out (a hole in a closed part). Fewer than 50 bytes past them may be a writer's padding.
  if (const std::uint64_t more = (bytes.size() - expected) / 50; more > 0)
    return "binary STL declares " + std::to_string(count) + " triangles, but the file holds " +
           std::to_string(more) + " more after them (a wrong count)";
  Welder welder(soup);
  std::vector<std::int64_t> triangle(3);
  for (std::uint32_t t = 0; t < count; ++t) {
    const std::size_t base = 84 + 50 * std::size_t{t} + 12;  // past the facet normal
    for (int c = 0; c < 3; ++c)
      triangle[c] = welder.index(Point(float_at(bytes, base + 12 * c), float_at(bytes, base + 12 * c + 4),
                                       float_at(bytes, base + 12 * c + 8)));
    soup->add_polygon(triangle);
  }
  return {};
}

std::string read_text(std::string_view bytes, PolygonSoup* soup) {
  text::Tokens in(bytes);
  bool ended = false;
  auto token = [&](std::string_view* out) { return in.next(out) || !(ended = true); };
  auto expect = [&](std::string_view word) {
    std::string_view t;
    return token(&t) && text::lower(t) == word;
  };
  // Running out of text is truncation, whatever was expected next.
  auto fail = [&](const std::string& what) {
    return ended ? std::string("file ends inside the solid (truncated)")
                 : "line " + std::to_string(in.line()) + ": " + what;
  };
  std::string_view t;
  if (!token(&t) || text::lower(t) != "solid") return "not an STL file (no 'solid' and not binary)";
  in.skip_line();  // the solid's name runs to the end of its line
  Welder welder(soup);
  std::vector<std::int64_t> triangle(3);
  for (;;) {
    if (!token(&t)) return fail("");
    const std::string word = text::lower(t);
    if (word == "endsolid") {
      // Some files hold several solids, one after another: one soup.
      in.skip_line();
      if (!token(&t)) return {};
      if (text::lower(t) != "solid") return fail("expected solid after endsolid, found '" + std::string(t) + "'");
      in.skip_line();
      continue;
    }
    if (word != "facet") return fail("expected facet or endsolid, found '" + std::string(t) + "'");
    if (!expect("normal")) return fail("facet without a normal");
    for (int k = 0; k < 3; ++k)
      if (!token(&t)) return fail("");
    if (!expect("outer") || !expect("loop")) return fail("facet without an outer loop");
    for (int c = 0; c < 3; ++c) {
      if (!expect("vertex")) return fail("a facet's loop must have three vertices");
      std::string_view x, y, z;
      Point p;
      if (!token(&x) || !token(&y) || !token(&z) || !text::parse_point(x, y, z, &p))
        return fail("vertex is not three numbers");
      triangle[c] = welder.index(p);
    }
    if (!expect("endloop") || !expect("endfacet")) return fail("a facet's loop must have three vertices");
    soup->add_polygon(triangle);
  }
}

// Binary files may begin with "solid" too: a file whose size matches its triangle count is binary.
bool is_binary(std::string_view bytes) {
  if (bytes.size() < 84) return false;
  std::uint32_t count;
  std::memcpy(&count, bytes.data() + 80, sizeof count);
  if (bytes.size() == 84 + 50 * std::uint64_t{count}) return true;
  const auto text = text::without_byte_order_mark(bytes);
  const auto first = text::tokens(text.substr(0, text.find('\n')), '\0');
  return first.empty() || text::lower(first[0]) != "solid";
}

}  // namespace

std::string read_stl(std::string_view bytes, PolygonSoup* soup) {
  return is_binary(bytes) ? read_binary(bytes, soup) : read_text(text::without_byte_order_mark(bytes), soup);
}

}  // namespace meshcast::geometry
