// Legacy VTK polydata (.vtk), as ParaView and 3D Slicer write models: ASCII or BINARY (big-
// endian), file version 4.2 (POLYGONS with per-cell counts) or 5.1 (OFFSETS and
// CONNECTIVITY arrays). POINTS and POLYGONS are read; VERTICES and LINES are skipped;
// TRIANGLE_STRIPS are converted; attribute data after them is ignored.
#include <cstdint>
#include <cstring>
#include <sstream>

#include "refine/core/log.h"
#include "refine/mesh/mesh_read_detail.h"

namespace refine::mesh_read_detail {
namespace {

class Cursor {
 public:
  Cursor(const std::string& path, const std::string& text) : path_(path), text_(text) {}

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  // The next non-empty line, as tokens.
  std::vector<std::string> line() {
    while (pos_ < text_.size()) {
      const auto end = std::min(text_.find('\n', pos_), text_.size());
      std::istringstream in(text_.substr(pos_, end - pos_));
      pos_ = end + 1;
      ++line_no_;
      std::vector<std::string> toks;
      std::string t;
      while (in >> t) toks.push_back(t);
      if (!toks.empty()) return toks;
    }
    return {};
  }
  // `count` numbers, ASCII tokens or big-endian binary of `type`.
  std::vector<double> numbers(std::size_t count, const std::string& type, bool binary) {
    std::vector<double> out;
    out.reserve(count);
    if (!binary) {
      for (std::size_t i = 0; i < count; ++i) {
        skip_space();
        const char* begin = text_.c_str() + pos_;
        char* end = nullptr;
        const double v = std::strtod(begin, &end);
        if (end == begin) bad(path_, "line " + std::to_string(line_no_) + ": expected a number");
        out.push_back(v);
        pos_ += static_cast<std::size_t>(end - begin);
      }
      return out;
    }
    const std::size_t size = type == "double" || type == "vtktypeint64" || type == "long" ? 8 : 4;
    if (pos_ + count * size > text_.size())
      bad(path_, "binary data ends early (" + std::to_string(count) + " values of " + type + ")");
    for (std::size_t i = 0; i < count; ++i) {
      unsigned char b[8];
      for (std::size_t k = 0; k < size; ++k)
        b[k] = static_cast<unsigned char>(text_[pos_ + size - 1 - k]);  // big-endian
      pos_ += size;
      if (type == "float") {
        float f;
        std::memcpy(&f, b, 4);
        out.push_back(f);
      } else if (type == "double") {
        double d;
        std::memcpy(&d, b, 8);
        out.push_back(d);
      } else if (size == 8) {
        std::int64_t v;
        std::memcpy(&v, b, 8);
        out.push_back(static_cast<double>(v));
      } else {
        std::int32_t v;
        std::memcpy(&v, b, 4);
        out.push_back(v);
      }
    }
    if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
    return out;
  }
  void skip_block_until_blank_line() {
    while (pos_ < text_.size()) {
      const auto end = std::min(text_.find('\n', pos_), text_.size());
      const bool blank = text_.find_first_not_of(" \t\r", pos_) >= end;
      pos_ = end + 1;
      if (blank) return;
    }
  }
  int line_number() const { return line_no_; }

 private:
  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_no_;
      ++pos_;
    }
  }
  const std::string& path_;
  const std::string& text_;
  std::size_t pos_ = 0;
  int line_no_ = 0;
};

long long count_of(const std::string& path, const std::vector<std::string>& toks, std::size_t i,
                   std::size_t bytes_each, std::size_t file_bytes) {
  if (toks.size() <= i) bad(path, toks[0] + ": missing count");
  char* end = nullptr;
  const long long n = std::strtoll(toks[i].c_str(), &end, 10);
  if (*end != '\0') bad(path, toks[0] + ": '" + toks[i] + "' is not a count");
  check_count(path, toks[0], n, file_bytes, bytes_each);
  return n;
}

}  // namespace

Mesh read_vtk_legacy(const std::string& path, const std::string& text) {
  Cursor c(path, text);
  const auto magic = c.line();
  if (magic.size() < 4 || magic[0] != "#" || magic[1] != "vtk")
    bad(path, "not a legacy VTK file (first line must be '# vtk DataFile Version x.y')");
  const bool version5 = magic.back().rfind("5.", 0) == 0;
  c.line();  // the free-text header line
  const auto encoding = c.line();
  if (encoding.empty() || (encoding[0] != "ASCII" && encoding[0] != "BINARY"))
    bad(path, "third line must be ASCII or BINARY");
  const bool binary = encoding[0] == "BINARY";
  const auto dataset = c.line();
  if (dataset.size() < 2 || dataset[0] != "DATASET" || dataset[1] != "POLYDATA")
    bad(path, "only DATASET POLYDATA is read (this file has " +
                  (dataset.size() > 1 ? dataset[1] : std::string("none")) + ")");
  Mesh mesh;
  int split = 0;
  bool have_points = false;
  while (!c.at_end()) {
    const auto kw = c.line();
    if (kw.empty()) break;
    const std::string& k = kw[0];
    if (k == "POINTS") {
      const long long n = count_of(path, kw, 1, binary ? 12 : 6, text.size());
      const std::string type = kw.size() > 2 ? kw[2] : "float";
      const auto v = c.numbers(static_cast<std::size_t>(3 * n), type, binary);
      for (long long i = 0; i < n; ++i)
        mesh.positions.push_back({v[3 * i], v[3 * i + 1], v[3 * i + 2]});
      have_points = true;
    } else if (k == "METADATA") {
      c.skip_block_until_blank_line();
    } else if (k == "POLYGONS" || k == "TRIANGLE_STRIPS" || k == "VERTICES" || k == "LINES") {
      if (!have_points) bad(path, k + " before POINTS");
      const long long a = count_of(path, kw, 1, 1, text.size());
      const long long b = count_of(path, kw, 2, 1, text.size());
      std::vector<std::vector<long long>> cells;
      if (version5) {  // a = offsets count, b = connectivity count
        const auto off_kw = c.line();
        const auto offsets = c.numbers(static_cast<std::size_t>(a),
                                       off_kw.size() > 1 ? off_kw[1] : "vtktypeint64", binary);
        const auto conn_kw = c.line();
        const auto conn = c.numbers(static_cast<std::size_t>(b),
                                    conn_kw.size() > 1 ? conn_kw[1] : "vtktypeint64", binary);
        for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
          std::vector<long long> cell;
          for (auto j = static_cast<long long>(offsets[i]);
               j < static_cast<long long>(offsets[i + 1]); ++j) {
            if (j < 0 || j >= b) bad(path, k + ": offsets run past the connectivity");
            cell.push_back(static_cast<long long>(conn[j]));
          }
          cells.push_back(std::move(cell));
        }
      } else {  // a cells, b integers: per cell its size, then the indices
        const auto v = c.numbers(static_cast<std::size_t>(b), "int", binary);
        std::size_t i = 0;
        for (long long cell = 0; cell < a; ++cell) {
          if (i >= v.size()) bad(path, k + ": fewer indices than the cells declare");
          const auto n = static_cast<std::size_t>(v[i++]);
          if (i + n > v.size()) bad(path, k + ": fewer indices than the cells declare");
          cells.emplace_back(v.begin() + i, v.begin() + i + n);
          i += n;
        }
      }
      if (k == "POLYGONS") {
        for (const auto& cell : cells) add_polygon(mesh, cell, path, "POLYGONS", split);
      } else if (k == "TRIANGLE_STRIPS") {
        for (const auto& s : cells)
          for (std::size_t i = 0; i + 2 < s.size(); ++i)  // alternate to keep the orientation
            add_polygon(mesh,
                        i % 2 ? std::vector<long long>{s[i + 1], s[i], s[i + 2]}
                              : std::vector<long long>{s[i], s[i + 1], s[i + 2]},
                        path, "TRIANGLE_STRIPS", split);
      }
    } else if (k == "POINT_DATA" || k == "CELL_DATA" || k == "FIELD") {
      break;  // attributes: not needed for refinement
    } else {
      bad(path, "line " + std::to_string(c.line_number()) + ": unexpected '" + k + "'");
    }
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  return mesh;
}

}  // namespace refine::mesh_read_detail
