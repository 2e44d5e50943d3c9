#include "refine/mesh/mesh_space.h"

#include <algorithm>

namespace refine {
namespace {

std::optional<CoordinateSpace> tag_in(const std::string& region) {
  const auto lps = region.find("SPACE=LPS"), ras = region.find("SPACE=RAS");
  if (lps == std::string::npos && ras == std::string::npos) return std::nullopt;
  return lps < ras ? CoordinateSpace::LPS : CoordinateSpace::RAS;
}

}  // namespace

const char* space_name(CoordinateSpace s) {
  return s == CoordinateSpace::LPS ? "LPS" : "RAS";
}

std::optional<CoordinateSpace> find_space_tag(const std::string& text, const std::string& ext) {
  if (ext == ".ply") {
    const auto end = text.find("end_header");
    return tag_in(text.substr(0, std::min(end, std::size_t{65536})));
  }
  if (ext == ".stl") return tag_in(text.substr(0, std::min(text.find('\n'), std::size_t{80})));
  if (ext == ".vtk") {  // "# vtk DataFile Version x.y", then the header line
    const auto first = text.find('\n');
    if (first == std::string::npos) return std::nullopt;
    return tag_in(text.substr(first + 1, text.find('\n', first + 1) - first - 1));
  }
  // OBJ and OFF: the comment lines before the first data line (OFF's keyword line aside).
  std::string comments;
  std::size_t pos = 0;
  for (int line = 0; line < 1000 && pos < text.size(); ++line) {
    const auto end = std::min(text.find('\n', pos), text.size());
    const std::string l = text.substr(pos, end - pos);
    pos = end + 1;
    if (l.rfind('#', 0) == 0)
      comments += l;
    else if (!(line == 0 && ext == ".off"))
      break;
  }
  return tag_in(comments);
}

void convert_space(std::vector<Vec3>& positions, CoordinateSpace from, CoordinateSpace to) {
  if (from == to) return;
  for (Vec3& p : positions) p = {-p.x, -p.y, p.z};
}

}  // namespace refine
