#pragma once
// Helpers shared by the mesh readers (mesh_read.cpp, mesh_read_vtk.cpp, mesh_read_vtp.cpp).
#include <cstdint>
#include <cstring>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "refine/core/errors.h"
#include "refine/mesh/mesh_space.h"
#include "refine/mesh/triangle_soup.h"

namespace refine::mesh_read_detail {

[[noreturn]] inline void bad(const std::string& path, const std::string& what) {
  throw InvalidInput(path + ": " + what);
}

// Adds a polygon, fan-triangulating it; indices are checked here so that none is dropped.
// `where` names the face for a message: a string, or a callable that makes one (built only
// when a message needs it: a PLY of 400k faces named every row before).
inline std::string where_text(const std::string& where) {
  return where;
}
template <typename Describe, typename = decltype(std::declval<const Describe&>()())>
std::string where_text(const Describe& describe) {
  return describe();
}

template <typename Where>
void add_polygon(TriangleSoup& mesh, const std::vector<long long>& poly, const std::string& path,
                 const Where& where, int& polygons_split) {
  if (poly.size() < 3) bad(path, where_text(where) + ": a face needs at least 3 vertices");
  for (long long i : poly)
    if (i < 0 || i >= static_cast<long long>(mesh.positions.size()))
      bad(path, where_text(where) + ": vertex index " + std::to_string(i) +
                    " is out of range [0, " + std::to_string(mesh.positions.size()) + ")");
  if (poly.size() > 3) ++polygons_split;
  for (std::size_t k = 1; k + 1 < poly.size(); ++k)
    mesh.triangles.push_back(
        {static_cast<int>(poly[0]), static_cast<int>(poly[k]), static_cast<int>(poly[k + 1])});
}

// Adds a triangle strip's triangles; a turn (a triangle with a repeated index, zero area) is
// counted in `turns` and adds none.
template <typename Where>
void add_strip(TriangleSoup& mesh, const std::vector<long long>& s, const std::string& path,
               const Where& where, int& polygons_split, int& turns) {
  for (std::size_t i = 0; i + 2 < s.size(); ++i) {
    if (s[i] == s[i + 1] || s[i + 1] == s[i + 2] || s[i] == s[i + 2]) {
      ++turns;
      continue;
    }
    // VTK's strip parity: every other triangle runs the other way round its corners.
    add_polygon(mesh,
                i % 2 ? std::vector<long long>{s[i + 1], s[i], s[i + 2]}
                      : std::vector<long long>{s[i], s[i + 1], s[i + 2]},
                path, where, polygons_split);
  }
}

// A binary number's type in the VTK formats (legacy and XML): its size, and whether it is an
// IEEE float or a signed integer.
struct BinaryType {
  int bytes = 0;
  bool floating = false, is_signed = true;
};

// The number in b[0, t.bytes) in the host's byte order (little-endian: x86, arm64), as a
// double; a reader swaps a big-endian file's bytes into that order first.
inline double decode_binary(const unsigned char* b, const BinaryType& t) {
  auto as = [b](auto v) {
    std::memcpy(&v, b, sizeof(v));
    return static_cast<double>(v);
  };
  if (t.floating) return t.bytes == 4 ? as(float{}) : as(double{});
  switch (t.bytes) {
    case 1:
      return t.is_signed ? as(std::int8_t{}) : as(std::uint8_t{});
    case 2:
      return t.is_signed ? as(std::int16_t{}) : as(std::uint16_t{});
    case 4:
      return t.is_signed ? as(std::int32_t{}) : as(std::uint32_t{});
    default:
      return t.is_signed ? as(std::int64_t{}) : as(std::uint64_t{});
  }
}

inline void check_count(const std::string& path, const std::string& what, long long count,
                        std::size_t file_bytes, std::size_t min_bytes_each) {
  if (count < 0 || static_cast<unsigned long long>(count) * min_bytes_each > file_bytes + 16)
    bad(path,
        "header claims " + std::to_string(count) + " " + what + ", more than the file can hold");
}

// Splits ASCII content into lines of whitespace-separated tokens, skipping blank lines and
// lines starting with '#'; remembers line numbers for messages.
struct AsciiLines {
  std::vector<std::vector<std::string>> tokens;
  std::vector<int> line_numbers;
};

inline AsciiLines split_lines(const std::string& text, std::size_t start = 0) {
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

inline double to_double(const std::string& path, int line, const std::string& tok) {
  char* end = nullptr;
  const double v = std::strtod(tok.c_str(), &end);
  if (end == tok.c_str() || *end != '\0')
    bad(path, "line " + std::to_string(line) + ": '" + tok + "' is not a number");
  return v;
}

inline long long to_integer(const std::string& path, int line, const std::string& tok) {
  char* end = nullptr;
  const long long v = std::strtoll(tok.c_str(), &end, 10);
  if (end == tok.c_str() || *end != '\0')
    bad(path, "line " + std::to_string(line) + ": '" + tok + "' is not an integer");
  return v;
}

// PLY, ASCII and binary (mesh_read_ply.cpp).
TriangleSoup read_ply(const std::string& path, const std::string& text);
// The most bytes a binary PLY whose header `text` holds can have (header included), from its
// element counts and property types; nothing for ASCII or while the header is incomplete.
std::optional<std::uintmax_t> ply_binary_data_bound(const std::string& path,
                                                    const std::string& text,
                                                    std::uintmax_t file_size);

// The legacy VTK polydata reader (ASCII and binary, file versions 4.2 and 5.1).
TriangleSoup read_vtk_legacy(const std::string& path, const std::string& text);

// VTK XML PolyData (.vtp; mesh_read_vtp.cpp), and its field-data SPACE tag where it has one.
TriangleSoup read_vtk_xml(const std::string& path, const std::string& text,
                          std::optional<CoordinateSpace>* space_tag);

}  // namespace refine::mesh_read_detail
