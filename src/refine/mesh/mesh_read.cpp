#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/mesh_read_detail.h"

namespace refine {
namespace {

using mesh_read_detail::add_polygon;
using mesh_read_detail::bad;
using mesh_read_detail::check_count;

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

std::string slurp(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw IoError(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Splits ASCII content into lines of whitespace-separated tokens, skipping blank lines and
// lines starting with '#'; remembers line numbers for messages.
struct AsciiLines {
  std::vector<std::vector<std::string>> tokens;
  std::vector<int> line_numbers;
};

AsciiLines split_lines(const std::string& text, std::size_t start = 0) {
  AsciiLines out;
  int line_no = 1;
  for (std::size_t i = 0; i < start; ++i)
    if (text[i] == '\n') ++line_no;
  std::size_t pos = start;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::istringstream in(text.substr(pos, end - pos));
    std::vector<std::string> toks;
    std::string t;
    while (in >> t) toks.push_back(t);
    if (!toks.empty() && toks[0][0] != '#') {
      out.tokens.push_back(std::move(toks));
      out.line_numbers.push_back(line_no);
    }
    ++line_no;
    pos = end + 1;
  }
  return out;
}

double to_double(const std::string& path, int line, const std::string& tok) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (end == tok.c_str() || *end != '\0')
    bad(path, "line " + std::to_string(line) + ": '" + tok + "' is not a number");
  return v;
}

long long to_integer(const std::string& path, int line, const std::string& tok) {
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  if (end == tok.c_str() || *end != '\0')
    bad(path, "line " + std::to_string(line) + ": '" + tok + "' is not an integer");
  return v;
}

Mesh read_off(const std::string& path, const std::string& text) {
  const AsciiLines lines = split_lines(text);
  Mesh mesh;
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

Mesh read_obj(const std::string& path, const std::string& text) {
  const AsciiLines lines = split_lines(text);
  Mesh mesh;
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

struct PlyProperty {
  std::string name, type, list_count_type;  // list_count_type empty for scalars
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

int ply_type_size(const std::string& path, const std::string& t) {
  static const std::map<std::string, int> sizes = {
      {"char", 1},   {"int8", 1},    {"uchar", 1},  {"uint8", 1},  {"short", 2}, {"int16", 2},
      {"ushort", 2}, {"uint16", 2},  {"int", 4},    {"int32", 4},  {"uint", 4},  {"uint32", 4},
      {"float", 4},  {"float32", 4}, {"double", 8}, {"float64", 8}};
  const auto it = sizes.find(t);
  if (it == sizes.end()) bad(path, "PLY property type '" + t + "' is unknown");
  return it->second;
}

class PlyBinaryCursor {
 public:
  PlyBinaryCursor(const std::string& path, const std::string& data, std::size_t pos, bool swap)
      : path_(path), data_(data), pos_(pos), swap_(swap) {}
  double read(const std::string& type) {
    const int n = ply_type_size(path_, type);
    if (pos_ + n > data_.size()) bad(path_, "binary data ends early (truncated file)");
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    if (type == "char" || type == "int8") return static_cast<std::int8_t>(b[0]);
    if (type == "uchar" || type == "uint8") return b[0];
    if (type == "short" || type == "int16") return as<std::int16_t>(b);
    if (type == "ushort" || type == "uint16") return as<std::uint16_t>(b);
    if (type == "int" || type == "int32") return as<std::int32_t>(b);
    if (type == "uint" || type == "uint32") return as<std::uint32_t>(b);
    if (type == "float" || type == "float32") return as<float>(b);
    return as<double>(b);
  }

 private:
  template <typename T>
  static double as(const unsigned char* b) {
    T v;
    std::memcpy(&v, b, sizeof(T));
    return static_cast<double>(v);
  }
  const std::string& path_;
  const std::string& data_;
  std::size_t pos_;
  bool swap_;
};

Mesh read_ply(const std::string& path, const std::string& text) {
  if (text.rfind("ply", 0) != 0) bad(path, "not a PLY file (must start with 'ply')");
  const std::size_t header_end = text.find("end_header");
  if (header_end == std::string::npos || header_end > (1u << 20))
    bad(path, "PLY header has no 'end_header' line");
  std::size_t data_start = text.find('\n', header_end);
  data_start = data_start == std::string::npos ? text.size() : data_start + 1;
  const AsciiLines header = split_lines(text.substr(0, header_end));
  std::string format;
  std::vector<PlyElement> elements;
  for (std::size_t li = 1; li < header.tokens.size(); ++li) {
    const auto& t = header.tokens[li];
    if (t[0] == "format" && t.size() >= 2) {
      format = t[1];
    } else if (t[0] == "element" && t.size() >= 3) {
      PlyElement e;
      e.name = t[1];
      e.count = to_integer(path, header.line_numbers[li], t[2]);
      check_count(path, e.name + " elements", e.count, text.size(), 1);
      elements.push_back(e);
    } else if (t[0] == "property" && !elements.empty()) {
      PlyProperty p;
      if (t.size() >= 5 && t[1] == "list") {
        p.list_count_type = t[2];
        p.type = t[3];
        p.name = t[4];
      } else if (t.size() >= 3) {
        p.type = t[1];
        p.name = t[2];
      } else {
        bad(path, "malformed PLY property line " + std::to_string(header.line_numbers[li]));
      }
      elements.back().properties.push_back(p);
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    bad(path, "PLY format '" + format + "' is unknown");
  Mesh mesh;
  int split = 0;
  auto vertex_element = std::find_if(elements.begin(), elements.end(),
                                     [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex_element == elements.end()) bad(path, "PLY has no vertex element");
  if (std::none_of(elements.begin(), elements.end(),
                   [](const PlyElement& e) { return e.name == "face"; }))
    bad(path, "PLY has no face element");
  // Faces must come after vertices to be validated as they are read.
  if (std::find_if(elements.begin(), elements.end(),
                   [](const PlyElement& e) { return e.name == "face"; }) < vertex_element)
    bad(path, "PLY lists faces before vertices; refine-mesh needs vertices first");
  for (const auto& e : elements)
    if (e.name == "vertex") {
      int found = 0;
      for (const auto& p : e.properties)
        if (p.list_count_type.empty() && (p.name == "x" || p.name == "y" || p.name == "z")) ++found;
      if (found != 3) bad(path, "PLY vertex element lacks x, y or z");
    }

  // One decoder for both encodings; `next(type, integral)` supplies the record's numbers.
  auto decode = [&](const PlyElement& e, const std::string& where, auto&& next) {
    Vec3 p;
    std::vector<long long> poly;
    for (const auto& prop : e.properties) {
      if (!prop.list_count_type.empty()) {
        const double n = next(prop.list_count_type, true);
        if (n < 0 || n > 1e6)
          bad(path, where + ": PLY list length is invalid in element " + e.name);
        for (int j = 0; j < static_cast<int>(n); ++j) {
          const double idx = next(prop.type, true);
          if (e.name == "face") poly.push_back(static_cast<long long>(idx));
        }
      } else {
        const double v = next(prop.type, false);
        if (e.name == "vertex") {
          if (prop.name == "x") p.x = v;
          if (prop.name == "y") p.y = v;
          if (prop.name == "z") p.z = v;
        }
      }
    }
    if (e.name == "vertex") mesh.positions.push_back(p);
    if (e.name == "face") add_polygon(mesh, poly, path, where, split);
  };

  if (format == "ascii") {
    const AsciiLines body = split_lines(text, data_start);
    std::size_t li = 0;
    for (const auto& e : elements) {
      for (long long r = 0; r < e.count; ++r, ++li) {
        if (li >= body.tokens.size())
          bad(path, "file ends early in element '" + e.name + "' (truncated?)");
        const auto& t = body.tokens[li];
        const int ln = body.line_numbers[li];
        std::size_t k = 0;
        decode(e, "line " + std::to_string(ln), [&](const std::string&, bool integral) {
          if (k >= t.size()) bad(path, "line " + std::to_string(ln) + ": too few values");
          const std::string& tok = t[k++];
          return integral ? static_cast<double>(to_integer(path, ln, tok))
                          : to_double(path, ln, tok);
        });
      }
    }
  } else {
    const bool big = format == "binary_big_endian";
    const std::uint16_t probe = 1;
    const bool host_little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
    PlyBinaryCursor cur(path, text, data_start, big == host_little);
    for (const auto& e : elements)
      for (long long r = 0; r < e.count; ++r)
        decode(e, "face " + std::to_string(r),
               [&](const std::string& type, bool) { return cur.read(type); });
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  return mesh;
}

// STL stores every triangle with its own corners; corners with bit-identical coordinates
// are welded into one vertex, which is how STL writers encode shared vertices.
struct StlWelder {
  Mesh mesh;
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

Mesh read_stl(const std::string& path, const std::string& text) {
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

}  // namespace

Mesh read_mesh(const std::string& path, std::optional<CoordinateSpace>* space_tag) {
  const std::string ext = lower_extension(path);
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl" && ext != ".vtk")
    throw InvalidInput(path + ": unsupported mesh format (use .off, .obj, .ply, .stl or .vtk)");
  const std::string text = slurp(path);
  Mesh mesh;
  if (ext == ".off") mesh = read_off(path, text);
  if (ext == ".obj") mesh = read_obj(path, text);
  if (ext == ".ply") mesh = read_ply(path, text);
  if (ext == ".stl") mesh = read_stl(path, text);
  if (ext == ".vtk") mesh = mesh_read_detail::read_vtk_legacy(path, text);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    if (!is_finite(mesh.positions[i]))
      bad(path, "vertex " + std::to_string(i) + " has a non-finite coordinate");
  if (mesh.triangles.empty()) bad(path, "mesh has no faces");
  if (space_tag) *space_tag = find_space_tag(text, ext);
  return mesh;
}

}  // namespace refine
