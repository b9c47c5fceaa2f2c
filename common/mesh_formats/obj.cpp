// Wavefront OBJ: "v x y z" and "f i j k ..." records (an index may carry /texture/normal
// parts and count back from the end when negative); every other record is skipped.
#include <string>

#include "common/mesh_formats/polygon_soup.hpp"
#include "common/mesh_formats/text_tokens.hpp"

namespace meshcast::geometry {

std::string read_obj(std::string_view bytes, PolygonSoup* soup) {
  text::Lines in(bytes);
  std::string_view line;
  std::vector<std::int64_t> polygon;
  std::vector<std::string_view> toks;
  auto at = [&] { return "line " + std::to_string(in.number()) + ": "; };
  soup->first_number = 1;
  while (in.next(&line)) {
    text::split_tokens(line, '#', &toks);
    if (toks.empty()) continue;
    if (toks[0] == "v") {
      Point p;
      if (toks.size() < 4 || !text::parse_point(toks[1], toks[2], toks[3], &p))
        return at() + "vertex is not three numbers";
      soup->points.push_back(p);
    } else if (toks[0] == "f") {
      if (toks.size() < 4) return at() + "face has fewer than 3 vertices";
      polygon.clear();
      for (std::size_t i = 1; i < toks.size(); ++i) {
        std::int64_t index = 0;
        if (!text::parse(toks[i].substr(0, toks[i].find('/')), &index) || index == 0)
          return at() + "face has a bad vertex index '" + std::string(toks[i]) + "'";
        // 1-based; -1 is the vertex defined last. Past the end stays out of range for mesh_io, which
        // names it in the file's numbers; before the first is caught here, where -N is still known.
        const auto defined = static_cast<std::int64_t>(soup->points.size());
        if (index < -defined)
          return at() + "face references vertex " + std::string(toks[i]) + " but only " + std::to_string(defined) +
                 " vertices come before it";
        polygon.push_back(index > 0 ? index - 1 : defined + index);
      }
      soup->add_polygon(polygon);
    }
  }
  return {};
}

}  // namespace meshcast::geometry
