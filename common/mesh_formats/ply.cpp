// PLY, text or binary (either byte order): the header's elements and properties are read in
// full; the vertex element's x, y, z and the face element's index list are kept, every other
// property and element is skipped. Counts are checked against what the file can hold before
// anything is reserved.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>

#include "common/mesh_formats/polygon_soup.hpp"
#include "common/mesh_formats/text_tokens.hpp"

namespace meshcast::geometry {

namespace {

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

std::optional<Type> type_of(std::string_view name) {
  static constexpr std::pair<std::string_view, Type> kNames[] = {
      {"char", Type::int8},     {"int8", Type::int8},       {"uchar", Type::uint8},    {"uint8", Type::uint8},
      {"short", Type::int16},   {"int16", Type::int16},     {"ushort", Type::uint16},  {"uint16", Type::uint16},
      {"int", Type::int32},     {"int32", Type::int32},     {"uint", Type::uint32},    {"uint32", Type::uint32},
      {"float", Type::float32}, {"float32", Type::float32}, {"double", Type::float64}, {"float64", Type::float64}};
  for (const auto& [n, t] : kNames)
    if (n == name) return t;
  return std::nullopt;
}

std::size_t size_of(Type t) {
  switch (t) {
    case Type::int8:
    case Type::uint8:
      return 1;
    case Type::int16:
    case Type::uint16:
      return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32:
      return 4;
    case Type::float64:
      return 8;
  }
  return 1;
}

struct Property {
  std::string name;
  Type type;
  std::optional<Type> count_type;  // set for a list: its count's type, `type` its items'
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

enum class Encoding { text, little, big };

// Reads the body's values one at a time, in the file's encoding; false at the end of the data.
class Values {
 public:
  Values(std::string_view body, Encoding encoding) : body_(body), encoding_(encoding), tokens_(body) {}

  bool next(Type type, double* value) {
    if (encoding_ == Encoding::text) {
      std::string_view token;
      if (!tokens_.next(&token)) return false;
      float single = 0;  // a float property is rounded once, to float
      bad_ = type == Type::float32 ? !text::parse(token, &single) : !text::parse(token, value);
      if (type == Type::float32) *value = single;
      return !bad_;
    }
    const std::size_t n = size_of(type);
    if (body_.size() - offset_ < n) return false;
    unsigned char raw[8];
    std::memcpy(raw, body_.data() + offset_, n);
    offset_ += n;
    if ((encoding_ == Encoding::big) != (std::endian::native == std::endian::big)) std::reverse(raw, raw + n);
    *value = decode(type, raw);
    return true;
  }
  // Bytes (binary) or characters (text) left: no element can take less than one of them.
  std::size_t left() const { return body_.size() - (encoding_ == Encoding::text ? tokens_.position() : offset_); }
  bool bad() const { return bad_; }  // the last false came from a token that is not a number

 private:
  static double decode(Type type, const unsigned char* raw) {
    auto as = [&](auto v) {
      std::memcpy(&v, raw, sizeof v);
      return static_cast<double>(v);
    };
    switch (type) {
      case Type::int8:
        return as(std::int8_t{});
      case Type::uint8:
        return as(std::uint8_t{});
      case Type::int16:
        return as(std::int16_t{});
      case Type::uint16:
        return as(std::uint16_t{});
      case Type::int32:
        return as(std::int32_t{});
      case Type::uint32:
        return as(std::uint32_t{});
      case Type::float32:
        return as(float{});
      case Type::float64:
        return as(double{});
    }
    return 0;
  }
  std::string_view body_;
  Encoding encoding_;
  std::size_t offset_ = 0;
  text::Tokens tokens_;
  bool bad_ = false;
};

// The header, up to and including its end_header line; on success *body is what follows.
std::string read_header(std::string_view bytes, Encoding* encoding, std::vector<Element>* elements,
                        std::string_view* body) {
  text::Lines in(bytes);
  std::string_view line;
  auto at = [&] { return "line " + std::to_string(in.number()) + ": "; };
  if (!in.next(&line) || text::tokens(line, '\0') != std::vector<std::string_view>{"ply"})
    return "not a PLY file (no ply header)";
  bool format = false;
  while (in.next(&line)) {
    const auto toks = text::tokens(line, '\0');
    if (toks.empty() || toks[0] == "comment" || toks[0] == "obj_info") continue;
    if (toks[0] == "end_header") {
      if (!format) return "PLY header has no format line";
      const std::size_t end = static_cast<std::size_t>(line.data() + line.size() - bytes.data());
      *body = end < bytes.size() ? bytes.substr(end + 1) : std::string_view{};
      return {};
    }
    if (toks[0] == "format") {
      if (toks.size() != 3) return at() + "bad format line";
      if (toks[1] == "ascii")
        *encoding = Encoding::text;
      else if (toks[1] == "binary_little_endian")
        *encoding = Encoding::little;
      else if (toks[1] == "binary_big_endian")
        *encoding = Encoding::big;
      else
        return at() + "unknown PLY format '" + std::string(toks[1]) + "'";
      format = true;
    } else if (toks[0] == "element") {
      std::int64_t count = 0;
      if (toks.size() != 3 || !text::parse(toks[2], &count) || count < 0) return at() + "bad element line";
      elements->push_back({std::string(toks[1]), static_cast<std::uint64_t>(count), {}});
    } else if (toks[0] == "property") {
      if (elements->empty()) return at() + "property before any element";
      Property p;
      if (toks.size() == 5 && toks[1] == "list") {
        const auto count = type_of(toks[2]), item = type_of(toks[3]);
        if (!count || !item) return at() + "unknown property type";
        p = {std::string(toks[4]), *item, *count};
      } else if (toks.size() == 3) {
        const auto type = type_of(toks[1]);
        if (!type) return at() + "unknown property type '" + std::string(toks[1]) + "'";
        p = {std::string(toks[2]), *type, std::nullopt};
      } else {
        return at() + "bad property line";
      }
      elements->back().properties.push_back(p);
    } else {
      return at() + "unknown header line '" + std::string(toks[0]) + "'";
    }
  }
  return "file ends inside the PLY header (no end_header)";
}

}  // namespace

std::string read_ply(std::string_view bytes, PolygonSoup* soup) {
  Encoding encoding = Encoding::text;
  std::vector<Element> elements;
  std::string_view body;
  if (auto why = read_header(bytes, &encoding, &elements, &body); !why.empty()) return why;
  Values values(body, encoding);
  std::vector<std::int64_t> polygon;
  bool have_vertices = false, have_faces = false;
  for (const Element& e : elements) {
    if (e.properties.empty()) continue;  // nothing to read, however many
    // Every element takes at least a byte (or a character) of the body.
    if (e.count > values.left())
      return "element " + e.name + " declares " + std::to_string(e.count) +
             " items but the file has room for fewer (truncated)";
    int xyz[3] = {-1, -1, -1};
    int list = -1;
    for (int i = 0; i < static_cast<int>(e.properties.size()); ++i) {
      const Property& p = e.properties[static_cast<std::size_t>(i)];
      if (!p.count_type && (p.name == "x" || p.name == "y" || p.name == "z")) xyz[p.name[0] - 'x'] = i;
      if (p.count_type && list < 0 && (p.name == "vertex_indices" || p.name == "vertex_index")) list = i;
    }
    const bool vertex = e.name == "vertex" && !have_vertices, face = e.name == "face" && !have_faces;
    if (vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)) return "PLY vertex element has no x, y and z";
    if (face && list < 0) return "PLY face element has no vertex_indices list";
    have_vertices = have_vertices || vertex;
    have_faces = have_faces || face;
    auto truncated = [&] {
      return values.bad() ? "element " + e.name + " has a value that is not a number"
                          : "file ends inside element " + e.name + " (truncated)";
    };
    for (std::uint64_t k = 0; k < e.count; ++k) {
      Point point;
      for (int i = 0; i < static_cast<int>(e.properties.size()); ++i) {
        const Property& p = e.properties[static_cast<std::size_t>(i)];
        double value = 0;
        if (!p.count_type) {
          if (!values.next(p.type, &value)) return truncated();
          for (int a = 0; a < 3; ++a)
            if (vertex && xyz[a] == i) point[a] = value;
          continue;
        }
        double n = 0;
        if (!values.next(*p.count_type, &n)) return truncated();
        // Range first: converting an out-of-range double to an integer is undefined.
        if (!(n >= 0 && n <= double(values.left())) || n != std::trunc(n))
          return "element " + e.name + " " + std::to_string(k) + " has a bad list length";
        const bool keep = face && i == list;
        if (keep) polygon.clear();
        for (std::uint64_t j = 0; j < static_cast<std::uint64_t>(n); ++j) {
          if (!values.next(p.type, &value)) return truncated();
          if (keep) {
            if (!(std::abs(value) < 9e18) || value != std::trunc(value))
              return "face " + std::to_string(k) + " has a non-integer index";
            polygon.push_back(static_cast<std::int64_t>(value));
          }
        }
        if (keep) {
          if (polygon.size() < 3) return "face " + std::to_string(k) + " has fewer than 3 vertices";
          soup->add_polygon(polygon);
        }
      }
      if (vertex) soup->points.push_back(point);
    }
  }
  if (!have_vertices) return "PLY file has no vertex element";
  return {};
}

}  // namespace meshcast::geometry
