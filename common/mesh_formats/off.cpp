// OFF, in its text variants (OFF, COFF, NOFF, CNOFF, STOFF): one element per line, as every
// OFF writer puts them, with '#' comments and blank lines anywhere (CGAL writes both).
#include <string>

#include "common/mesh_formats/polygon_soup.hpp"
#include "common/mesh_formats/text_tokens.hpp"

namespace meshcast::geometry {

std::string read_off(std::string_view bytes, PolygonSoup* soup) {
  text::Lines in(bytes);
  std::string_view line;
  std::vector<std::string_view> toks;
  auto next_line = [&] {
    while (in.next(&line)) {
      text::split_tokens(line, '#', &toks);
      if (!toks.empty()) return true;
    }
    return false;
  };
  auto at = [&] { return "line " + std::to_string(in.number()) + ": "; };
  if (!next_line()) return "empty file";
  const std::string magic = text::lower(toks[0]);
  if (magic.size() < 3 || magic.substr(magic.size() - 3) != "off") return "not an OFF file (no OFF header)";
  if (magic != "off" && magic != "coff" && magic != "noff" && magic != "cnoff" && magic != "stoff")
    return "OFF variant " + std::string(toks[0]) + " is not supported (OFF, COFF, NOFF, CNOFF and STOFF are)";
  if (toks.size() > 1 && text::lower(toks[1]) == "binary") return "binary OFF is not supported (text OFF is)";
  std::vector<std::string_view> counts(toks.begin() + 1, toks.end());
  if (counts.empty()) {
    if (!next_line()) return "file ends before the vertex and face counts";
    counts = toks;
  }
  std::int64_t nv = 0, nf = 0;
  if (counts.size() < 2 || !text::parse(counts[0], &nv) || !text::parse(counts[1], &nf) || nv < 0 || nf < 0)
    return at() + "bad vertex/face counts";
  for (std::int64_t v = 0; v < nv; ++v) {
    if (!next_line())
      return "file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices (truncated)";
    Point p;
    if (toks.size() < 3 || !text::parse_point(toks[0], toks[1], toks[2], &p))
      return at() + "vertex " + std::to_string(v) + " is not three numbers";
    soup->points.push_back(p);
  }
  std::vector<std::int64_t> polygon;
  for (std::int64_t f = 0; f < nf; ++f) {
    if (!next_line())
      return "file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces (truncated)";
    std::int64_t k = 0;
    if (!text::parse(toks[0], &k) || k < 3) return at() + "face " + std::to_string(f) + " has no vertex count >= 3";
    if (static_cast<std::int64_t>(toks.size()) < k + 1)
      return at() + "face " + std::to_string(f) + " lists fewer than " + std::to_string(k) + " vertices (truncated)";
    polygon.resize(static_cast<std::size_t>(k));
    for (std::int64_t i = 0; i < k; ++i)
      if (!text::parse(toks[static_cast<std::size_t>(i + 1)], &polygon[static_cast<std::size_t>(i)]))
        return at() + "face " + std::to_string(f) + " has a non-integer index";
    soup->add_polygon(polygon);  // values after the indices: the face's colour
  }
  return {};
}

}  // namespace meshcast::geometry
