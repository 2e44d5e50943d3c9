#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/input_file.h"
#include "refine/core/log.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/mesh_read_detail.h"

namespace refine {
namespace {

using mesh_read_detail::add_polygon;
using mesh_read_detail::AsciiLines;
using mesh_read_detail::bad;
using mesh_read_detail::check_count;
using mesh_read_detail::read_ply;
using mesh_read_detail::split_lines;
using mesh_read_detail::to_double;
using mesh_read_detail::to_integer;

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

TriangleSoup read_off(const std::string& path, const std::string& text) {
  const AsciiLines lines = split_lines(text);
  TriangleSoup mesh;
  if (lines.tokens.empty() || lines.tokens[0][0] != "OFF")
    bad(path, "not an OFF file (first line must be OFF)");
  std::size_t li = 1;
  std::vector<std::string> counts(lines.tokens[0].begin() + 1, lines.tokens[0].end());
  if (counts.empty()) {
    if (lines.tokens.size() < 2) bad(path, "missing vertex/face counts");
    counts = lines.tokens[1];
    li = 2;
  }
  if (counts.size() < 2) bad(path, "the counts line needs vertex and face counts");
  const int cl = lines.line_numbers[li - 1];
  const long long nv = to_integer(path, cl, counts[0]);
  const long long nf = to_integer(path, cl, counts[1]);
  check_count(path, "vertices", nv, text.size(), 6);
  check_count(path, "faces", nf, text.size(), 8);
  if (lines.tokens.size() < li + nv + nf)
    bad(path, "file ends early: header promises " + std::to_string(nv) + " vertices and " +
                  std::to_string(nf) + " faces");
  mesh.positions.reserve(nv);
  for (long long v = 0; v < nv; ++v, ++li) {
    const auto& t = lines.tokens[li];
    const int ln = lines.line_numbers[li];
    if (t.size() < 3) bad(path, "line " + std::to_string(ln) + ": a vertex needs 3 coordinates");
    mesh.positions.push_back(
        {to_double(path, ln, t[0]), to_double(path, ln, t[1]), to_double(path, ln, t[2])});
  }
  int split = 0;
  for (long long f = 0; f < nf; ++f, ++li) {
    const auto& t = lines.tokens[li];
    const int ln = lines.line_numbers[li];
    const long long n = to_integer(path, ln, t[0]);
    if (n < 3 || static_cast<std::size_t>(n) + 1 > t.size())
      bad(path, "line " + std::to_string(ln) + ": face lists fewer indices than it declares");
    std::vector<long long> poly;
    for (long long k = 1; k <= n; ++k) poly.push_back(to_integer(path, ln, t[k]));
    add_polygon(mesh, poly, path, "line " + std::to_string(ln), split);
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  return mesh;
}

TriangleSoup read_obj(const std::string& path, const std::string& text) {
  const AsciiLines lines = split_lines(text);
  TriangleSoup mesh;
  int split = 0;
  for (std::size_t li = 0; li < lines.tokens.size(); ++li) {
    const auto& t = lines.tokens[li];
    const int ln = lines.line_numbers[li];
    if (t[0] == "v") {
      if (t.size() < 4) bad(path, "line " + std::to_string(ln) + ": 'v' needs 3 coordinates");
      mesh.positions.push_back(
          {to_double(path, ln, t[1]), to_double(path, ln, t[2]), to_double(path, ln, t[3])});
    } else if (t[0] == "f") {
      std::vector<long long> poly;
      for (std::size_t k = 1; k < t.size(); ++k) {
        const long long i = to_integer(path, ln, t[k].substr(0, t[k].find('/')));
        if (i == 0) bad(path, "line " + std::to_string(ln) + ": OBJ indices start at 1, not 0");
        // Negative indices count back from the last vertex read so far (OBJ specification).
        poly.push_back(i > 0 ? i - 1 : static_cast<long long>(mesh.positions.size()) + i);
      }
      add_polygon(mesh, poly, path, "line " + std::to_string(ln), split);
    } else if (t[0] == "l" || t[0] == "p") {
      bad(path, "line " + std::to_string(ln) + ": line/point elements are not a surface");
    }
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  return mesh;
}

// STL stores every triangle with its own corners; corners with bit-identical coordinates
// are welded into one vertex, which is how STL writers encode shared vertices.
struct StlWelder {
  TriangleSoup mesh;
  std::map<std::array<double, 3>, int> index;
  void add(const std::array<Vec3, 3>& corners) {
    Triangle t{};
    for (int c = 0; c < 3; ++c) {
      const std::array<double, 3> key{corners[c].x, corners[c].y, corners[c].z};
      const auto it = index.find(key);
      if (it != index.end()) {
        t[c] = it->second;
      } else {
        t[c] = static_cast<int>(mesh.positions.size());
        index.emplace(key, t[c]);
        mesh.positions.push_back(corners[c]);
      }
    }
    mesh.triangles.push_back(t);
  }
};

TriangleSoup read_stl(const std::string& path, const std::string& text) {
  StlWelder weld;
  if (text.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, text.data() + 80, 4);
    if (84 + 50ull * n == text.size()) {
      for (std::uint32_t f = 0; f < n; ++f) {
        const char* rec = text.data() + 84 + 50ull * f + 12;
        std::array<Vec3, 3> c;
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, rec + 12 * k, 12);
          c[k] = {xyz[0], xyz[1], xyz[2]};
        }
        weld.add(c);
      }
      return weld.mesh;
    }
  }
  if (text.rfind("solid", 0) != 0)
    bad(path, "neither a binary STL (size does not match its triangle count) nor ASCII STL");
  const AsciiLines lines = split_lines(text);
  std::vector<Vec3> corners;
  bool ended = false;
  for (std::size_t li = 0; li < lines.tokens.size(); ++li) {
    const auto& t = lines.tokens[li];
    const int ln = lines.line_numbers[li];
    if (t[0] == "vertex") {
      if (t.size() < 4) bad(path, "line " + std::to_string(ln) + ": vertex needs 3 numbers");
      corners.push_back(
          {to_double(path, ln, t[1]), to_double(path, ln, t[2]), to_double(path, ln, t[3])});
    } else if (t[0] == "endloop") {
      if (corners.size() != 3)
        bad(path, "line " + std::to_string(ln) + ": a facet must have exactly 3 vertices");
      weld.add({corners[0], corners[1], corners[2]});
      corners.clear();
    } else if (t[0] == "endsolid") {
      ended = true;
    }
  }
  if (!ended) bad(path, "ASCII STL has no 'endsolid' (truncated?)");
  return weld.mesh;
}

// Where a mesh file is text: all of OFF, OBJ and ASCII STL/PLY/VTK; the header of binary PLY
// and VTK; none of binary STL. Unknown (nullopt) until the chunks read hold the header.
std::optional<std::size_t> text_extent(const std::string& ext, const std::string& text,
                                       std::uintmax_t file_size) {
  constexpr std::size_t all = std::string::npos;
  if (ext == ".stl") {
    std::uint32_t n = 0;
    if (text.size() >= 84) std::memcpy(&n, text.data() + 80, 4);
    return text.size() >= 84 && 84 + 50ull * n == file_size ? 0 : all;
  }
  if (ext == ".ply") {
    const std::size_t end = text.find("end_header");
    if (end == std::string::npos) return std::nullopt;
    const AsciiLines header = split_lines(text.substr(0, end));
    for (const auto& line : header.tokens)
      if (line[0] == "format") return line.size() > 1 && line[1] == "ascii" ? all : end;
    return end;
  }
  if (ext == ".vtk") {
    // The third non-empty line names the encoding, as the reader's Cursor reads it.
    std::size_t pos = 0;
    for (int line = 0; line < 3;) {
      const std::size_t eol = text.find('\n', pos);
      if (eol == std::string::npos) return std::nullopt;
      std::istringstream words(text.substr(pos, eol - pos));
      std::string first;
      if (words >> first && ++line == 3) {
        std::transform(first.begin(), first.end(), first.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        return first == "ascii" ? all : eol;
      }
      pos = eol + 1;
    }
  }
  return all;
}

// A NUL byte where the file must be text ends the read at the chunk that holds it, so a sparse
// or zero-filled file of gigabytes is refused after 1 MB instead of being read whole.
ChunkCheck refuse_nul_in_text(const std::string& path, const std::string& ext) {
  auto extent = std::make_shared<std::optional<std::size_t>>();
  return [path, ext, extent](const std::string& text, std::size_t begin, std::uintmax_t size) {
    if (!*extent) *extent = text_extent(ext, text, size);
    const std::size_t end = std::min(text.size(), extent->value_or(text.size()));
    if (begin >= end) return;
    const void* nul = std::memchr(text.data() + begin, '\0', end - begin);
    if (nul == nullptr) return;
    const auto at = std::to_string(static_cast<const char*>(nul) - text.data());
    if (ext == ".stl")
      bad(path,
          "neither a binary STL (size does not match its triangle count) nor ASCII STL "
          "(NUL byte at offset " +
              at + ")");
    bad(path, "NUL byte at offset " + at + " in text (a sparse or zero-filled file?)");
  };
}

// A VTK XML file is text up to its appended data, which may hold any bytes: a NUL before
// the <AppendedData> tag ends the read, as in the text formats. The tag is looked for in each
// chunk (and the tail of the one before), not in the whole text again.
ChunkCheck refuse_nul_before_appended_data(const std::string& path) {
  auto appended = std::make_shared<bool>(false);
  return [path, appended](const std::string& text, std::size_t begin, std::uintmax_t) {
    if (*appended) return;
    static const std::string tag = "<AppendedData";
    const std::size_t from = begin > tag.size() ? begin - tag.size() : 0;
    const std::size_t at = text.find(tag, from);
    *appended = at != std::string::npos;
    const std::size_t end = *appended ? at : text.size();
    if (begin >= end) return;
    if (const void* nul = std::memchr(text.data() + begin, '\0', end - begin))
      bad(path, "NUL byte at offset " +
                    std::to_string(static_cast<const char*>(nul) - text.data()) +
                    " in its XML (a sparse or zero-filled file?)");
  };
}

// A binary PLY is refused once its header is read if the file is larger than its elements can
// be: a sparse or padded file claiming 4 vertices is then not read whole (4 GB) first.
ChunkCheck refuse_ply_beyond_its_header(const std::string& path, ChunkCheck text_check) {
  auto judged = std::make_shared<bool>(false);
  return
      [path, text_check, judged](const std::string& text, std::size_t begin, std::uintmax_t size) {
        text_check(text, begin, size);
        if (*judged || text.find("end_header") == std::string::npos) return;
        *judged = true;
        const auto bound = mesh_read_detail::ply_binary_data_bound(path, text, size);
        if (bound && size > *bound + 16)
          bad(path, std::to_string(size) + " bytes, more than the " + std::to_string(*bound) +
                        " its header's elements can hold (a padded or sparse file?)");
      };
}

}  // namespace

TriangleSoup read_mesh(const std::string& path, std::optional<CoordinateSpace>* space_tag) {
  const std::string ext = lower_extension(path);
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl" && ext != ".vtk" &&
      ext != ".vtp")
    throw InvalidInput(path +
                       ": unsupported mesh format (use .off, .obj, .ply, .stl, .vtk or .vtp)");
  ChunkCheck check =
      ext == ".vtp" ? refuse_nul_before_appended_data(path) : refuse_nul_in_text(path, ext);
  if (ext == ".ply") check = refuse_ply_beyond_its_header(path, std::move(check));
  const std::string text = read_regular_file(path, check);
  TriangleSoup mesh;
  if (ext == ".off") mesh = read_off(path, text);
  if (ext == ".obj") mesh = read_obj(path, text);
  if (ext == ".ply") mesh = read_ply(path, text);
  if (ext == ".stl") mesh = read_stl(path, text);
  if (ext == ".vtk") mesh = mesh_read_detail::read_vtk_legacy(path, text);
  std::optional<CoordinateSpace> vtp_space;
  if (ext == ".vtp") mesh = mesh_read_detail::read_vtk_xml(path, text, &vtp_space);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    if (!is_finite(mesh.positions[i]))
      bad(path, "vertex " + std::to_string(i) + " has a non-finite coordinate");
  if (mesh.triangles.empty()) bad(path, "mesh has no faces");
  if (space_tag) *space_tag = ext == ".vtp" ? vtp_space : find_space_tag(text, ext);
  return mesh;
}

}  // namespace refine
