// Legacy VTK polydata (.vtk), as ParaView, 3D Slicer and VTK's own writer produce models:
// ASCII or BINARY (big-endian), file version 4.2 (POLYGONS with per-cell counts) or 5.1
// (OFFSETS and CONNECTIVITY arrays), keywords in any case. FIELD data (VTK 9 writes it before
// POINTS) is skipped; POINTS and POLYGONS are read; VERTICES and LINES are skipped;
// TRIANGLE_STRIPS are converted (the zero-area turns with a repeated index dropped);
// attribute data after them is ignored. Every count is checked against the bytes left in the
// file before anything is allocated.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <sstream>

#include "refine/core/log.h"
#include "refine/mesh/mesh_read_detail.h"

namespace refine::mesh_read_detail {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

BinaryType binary_type(const std::string& path, const std::string& name) {
  static const std::map<std::string, BinaryType> types = {{"char", {1, false, true}},
                                                          {"signed_char", {1, false, true}},
                                                          {"unsigned_char", {1, false, false}},
                                                          {"short", {2, false, true}},
                                                          {"unsigned_short", {2, false, false}},
                                                          {"int", {4, false, true}},
                                                          {"unsigned_int", {4, false, false}},
                                                          {"vtktypeint32", {4, false, true}},
                                                          {"vtktypeuint32", {4, false, false}},
                                                          {"vtkidtype", {4, false, true}},
                                                          {"long", {8, false, true}},
                                                          {"unsigned_long", {8, false, false}},
                                                          {"vtktypeint64", {8, false, true}},
                                                          {"vtktypeuint64", {8, false, false}},
                                                          {"float", {4, true, true}},
                                                          {"double", {8, true, true}}};
  const auto it = types.find(lower(name));
  if (it == types.end()) bad(path, "data type '" + name + "' is not one legacy VTK writes");
  return it->second;
}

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
  // The first token of the next non-empty line, lowercased, without consuming it.
  std::string peek_keyword() {
    const std::size_t pos = pos_;
    const int line_no = line_no_;
    const auto toks = line();
    pos_ = pos;
    line_no_ = line_no;
    return toks.empty() ? std::string() : lower(toks[0]);
  }
  // `count` numbers, ASCII tokens or big-endian binary of `type`.
  std::vector<double> numbers(std::size_t count, const std::string& type, bool binary) {
    const std::size_t left = text_.size() - std::min(pos_, text_.size());
    const BinaryType bt = binary_type(path_, type);
    // ASCII values take at least two bytes each (a digit and a separator).
    if (binary ? count > left / bt.bytes : count > left / 2 + 1)
      bad(path_, "file ends early: " + std::to_string(count) + " values of " + type +
                     " cannot fit in the " + std::to_string(left) + " bytes left");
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
    for (std::size_t i = 0; i < count; ++i) {
      unsigned char b[8];
      for (int k = 0; k < bt.bytes; ++k)
        b[k] = static_cast<unsigned char>(text_[pos_ + bt.bytes - 1 - k]);  // big-endian
      pos_ += bt.bytes;
      out.push_back(decode_binary(b, bt));
    }
    if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
    return out;
  }
  // `count` strings of a FIELD array: one per line in ASCII; in binary each behind a length
  // whose top two bits give its width (vtkDataWriter's encoding).
  void skip_strings(std::size_t count, bool binary) {
    if (!binary) {
      for (std::size_t i = 0; i < count; ++i)
        if (line().empty()) bad(path_, "FIELD string array ends early");
      return;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (pos_ >= text_.size()) bad(path_, "FIELD string array ends early");
      const auto first = static_cast<unsigned char>(text_[pos_]);
      const int width = first >> 6 == 3 ? 1 : first >> 6 == 2 ? 2 : first >> 6 == 1 ? 4 : 8;
      if (pos_ + width > text_.size()) bad(path_, "FIELD string array ends early");
      std::uint64_t length = first & (width == 8 ? 0xff : 0x3f);
      for (int k = 1; k < width; ++k)
        length = length << 8 | static_cast<unsigned char>(text_[pos_ + k]);
      pos_ += width;
      if (length > text_.size() - pos_) bad(path_, "FIELD string array ends early");
      pos_ += length;
    }
    if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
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
  if (end == toks[i].c_str() || *end != '\0')
    bad(path, toks[0] + ": '" + toks[i] + "' is not a count");
  check_count(path, toks[0], n, file_bytes, bytes_each);
  return n;
}

// A cell's entries as vertex indices: integers within long long, else refused.
std::vector<long long> cell_indices(const std::string& path, const std::string& kind,
                                    const double* v, std::size_t n) {
  std::vector<long long> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::floor(v[i]) == v[i] && std::abs(v[i]) < 9e18)) {
      std::ostringstream m;
      m << kind << ": " << v[i] << " is not a vertex index";
      bad(path, m.str());
    }
    out[i] = static_cast<long long>(v[i]);
  }
  return out;
}

// Calls cell(first, size) for each cell of a POLYGONS-like section, pointing into the
// numbers read (no copy of the connectivity). 4.2: `a` cells in `b` integers, each its size
// then its indices. 5.1: `a` offsets into `b` connectivity entries, starting at 0, never
// decreasing, ending at `b`.
template <typename Cell>
void for_each_cell(Cursor& c, const std::string& path, const std::string& k, long long a,
                   long long b, bool version5, bool binary, Cell&& cell) {
  if (!version5) {
    const auto v = c.numbers(static_cast<std::size_t>(b), "int", binary);
    std::size_t i = 0;
    for (long long n = 0; n < a; ++n) {
      if (i >= v.size()) bad(path, k + ": fewer indices than the cells declare");
      const double size = v[i++];
      if (!(size >= 0 && std::floor(size) == size && size <= double(v.size() - i))) {
        std::ostringstream m;
        m << k << ": cell " << n << " has size " << size << ", beyond the indices listed";
        bad(path, m.str());
      }
      cell(v.data() + i, static_cast<std::size_t>(size));
      i += static_cast<std::size_t>(size);
    }
    return;
  }
  const auto off_kw = c.line();
  if (off_kw.empty() || lower(off_kw[0]) != "offsets") bad(path, k + ": OFFSETS expected");
  const auto offsets = c.numbers(static_cast<std::size_t>(a),
                                 off_kw.size() > 1 ? off_kw[1] : "vtktypeint64", binary);
  const auto conn_kw = c.line();
  if (conn_kw.empty() || lower(conn_kw[0]) != "connectivity")
    bad(path, k + ": CONNECTIVITY expected");
  const auto conn = c.numbers(static_cast<std::size_t>(b),
                              conn_kw.size() > 1 ? conn_kw[1] : "vtktypeint64", binary);
  if (offsets.empty()) {
    if (b != 0) bad(path, k + ": connectivity without offsets");
    return;
  }
  if (offsets.front() != 0) bad(path, k + ": the first offset is not 0");
  if (offsets.back() != static_cast<double>(b))
    bad(path, k + ": the last offset is not the connectivity size " + std::to_string(b));
  // All checked before any cell is read: with the last offset at `b`, none can overrun.
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    if (!(offsets[i + 1] >= offsets[i]) || std::floor(offsets[i + 1]) != offsets[i + 1])
      bad(path, k + ": offset " + std::to_string(i + 1) + " goes backwards or is not an integer");
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i)
    cell(conn.data() + static_cast<std::size_t>(offsets[i]),
         static_cast<std::size_t>(offsets[i + 1] - offsets[i]));
}

// Skips `FIELD name n` and its n arrays (name, components, tuples, type, values; VTK 5.1
// may follow each with a METADATA block).
void skip_field(Cursor& c, const std::string& path, const std::vector<std::string>& kw, bool binary,
                std::size_t file_bytes) {
  const long long arrays = count_of(path, kw, 2, 1, file_bytes);
  for (long long i = 0; i < arrays; ++i) {
    const auto a = c.line();
    if (!a.empty() && lower(a[0]) == "null_array") continue;
    if (a.size() < 4)
      bad(path, "line " + std::to_string(c.line_number()) + ": malformed FIELD array");
    const long long comps = count_of(path, a, 1, 1, file_bytes);
    const long long tuples = count_of(path, a, 2, 1, file_bytes);
    if (comps > 0 && static_cast<std::size_t>(tuples) > (file_bytes + 16) / comps)
      bad(path, "FIELD array " + a[0] + " claims more values than the file can hold");
    const auto values = static_cast<std::size_t>(comps * tuples);
    if (lower(a[3]) == "string")
      c.skip_strings(values, binary);
    else
      c.numbers(values, a[3], binary);
    if (c.peek_keyword() == "metadata") {
      c.line();
      c.skip_block_until_blank_line();
    }
  }
}

}  // namespace

TriangleSoup read_vtk_legacy(const std::string& path, const std::string& text) {
  Cursor c(path, text);
  const auto magic = c.line();
  if (magic.size() < 4 || magic[0] != "#" || lower(magic[1]) != "vtk")
    bad(path, "not a legacy VTK file (first line must be '# vtk DataFile Version x.y')");
  const bool version5 = magic.back().rfind("5.", 0) == 0;
  c.line();  // the free-text header line
  const auto encoding = c.line();
  const std::string enc = encoding.empty() ? std::string() : lower(encoding[0]);
  if (enc != "ascii" && enc != "binary") bad(path, "third line must be ASCII or BINARY");
  const bool binary = enc == "binary";
  const auto dataset = c.line();
  if (dataset.size() < 2 || lower(dataset[0]) != "dataset" || lower(dataset[1]) != "polydata")
    bad(path, "only DATASET POLYDATA is read (this file has " +
                  (dataset.size() > 1 ? dataset[1] : std::string("none")) + ")");
  TriangleSoup mesh;
  int split = 0, turns = 0;
  bool have_points = false;
  while (!c.at_end()) {
    const auto kw = c.line();
    if (kw.empty()) break;
    const std::string k = lower(kw[0]);
    const std::string K = kw[0];
    if (k == "points") {
      const long long n = count_of(path, kw, 1, binary ? 3 : 6, text.size());
      const auto v =
          c.numbers(static_cast<std::size_t>(3 * n), kw.size() > 2 ? kw[2] : "float", binary);
      mesh.positions.reserve(static_cast<std::size_t>(n));
      for (long long i = 0; i < n; ++i)
        mesh.positions.push_back({v[3 * i], v[3 * i + 1], v[3 * i + 2]});
      have_points = true;
    } else if (k == "metadata") {
      c.skip_block_until_blank_line();
    } else if (k == "field") {
      skip_field(c, path, kw, binary, text.size());
    } else if (k == "polygons" || k == "triangle_strips" || k == "vertices" || k == "lines") {
      if (!have_points) bad(path, K + " before POINTS");
      const long long a = count_of(path, kw, 1, 1, text.size());
      const long long b = count_of(path, kw, 2, 1, text.size());
      for_each_cell(c, path, K, a, b, version5, binary, [&](const double* v, std::size_t n) {
        if (k == "polygons") {
          add_polygon(mesh, cell_indices(path, K, v, n), path, K, split);
        } else if (k == "triangle_strips") {
          add_strip(mesh, cell_indices(path, K, v, n), path, K, split, turns);
        }
      });
    } else if (k == "point_data" || k == "cell_data") {
      break;  // attributes: not needed for refinement
    } else {
      bad(path, "line " + std::to_string(c.line_number()) + ": unexpected '" + K + "'");
    }
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  if (turns > 0) logger()->debug("{}: {} zero-area strip turns dropped", path, turns);
  return mesh;
}

}  // namespace refine::mesh_read_detail
