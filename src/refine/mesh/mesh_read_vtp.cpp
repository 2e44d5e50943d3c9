// VTK XML PolyData (.vtp), as vtkXMLPolyDataWriter writes models (3D Slicer, ParaView, VTK and
// refine-mesh itself): every piece's Points and Polys, Strips converted (their zero-area turns
// dropped), Verts and Lines skipped; arrays in ASCII, inline base64 or appended raw or base64
// data, uncompressed or zlib-compressed (vtk_xml_payload.h). The field-data string array SPACE
// is 3D Slicer's coordinate tag. The XML itself is scanned by vtk_xml_document.h.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <string_view>

#include "refine/core/log.h"
#include "refine/mesh/mesh_read_detail.h"
#include "refine/mesh/vtk_xml_document.h"
#include "refine/mesh/vtk_xml_payload.h"

namespace refine::mesh_read_detail {
namespace {

using vtk_xml::Attributes;
using vtk_xml::DataArray;
using vtk_xml::Document;
using vtk_xml::Piece;

// A count no file of this size can hold: compressed, the coordinates and indices of a mesh
// take far more than a sixty-fourth of a byte each (offsets, an arithmetic sequence, compress
// best; zlib's largest ratio is ~1000).
constexpr long long kMaxValuesPerByte = 64;

BinaryType value_type(const std::string& path, const std::string& what, const std::string& name) {
  static const std::map<std::string, BinaryType> types = {
      {"Int8", {1, false, true}},    {"UInt8", {1, false, false}},  {"Int16", {2, false, true}},
      {"UInt16", {2, false, false}}, {"Int32", {4, false, true}},   {"UInt32", {4, false, false}},
      {"Int64", {8, false, true}},   {"UInt64", {8, false, false}}, {"Float32", {4, true, true}},
      {"Float64", {8, true, true}}};
  const auto it = types.find(name);
  if (it == types.end())
    bad(path, what + ": data type '" + name + "' is not a VTK XML number type");
  return it->second;
}

class Reader {
 public:
  Reader(const std::string& path, const Document& doc) : path_(path), doc_(doc) {
    const std::string order = vtk_xml::attribute(doc.file, "byte_order");
    encoding_.big_endian = order == "BigEndian";
    const std::string header = vtk_xml::attribute(doc.file, "header_type");
    if (!header.empty() && header != "UInt32" && header != "UInt64")
      bad(path, "header_type '" + header + "' (VTK writes UInt32 or UInt64)");
    encoding_.header_bytes = header == "UInt64" ? 8 : 4;
    const std::string compressor = vtk_xml::attribute(doc.file, "compressor");
    if (!compressor.empty() && compressor != "vtkZLibDataCompressor")
      bad(path, "compressed with " + compressor +
                    ", which this reader does not inflate (write it uncompressed or with "
                    "vtkZLibDataCompressor, VTK's default)");
    encoding_.compressed = !compressor.empty();
  }

  // `count` numbers of array `a` (named `what` in messages), as doubles.
  std::vector<double> numbers(const DataArray& a, const std::string& what,
                              std::size_t count) const {
    const std::string format = a.get("format");
    const BinaryType type = value_type(path_, what, a.get("type"));
    if (format == "ascii") {
      std::vector<double> v;
      v.reserve(std::min(count, a.content.size() / 2 + 1));
      const std::string text(a.content);
      const char* p = text.c_str();
      while (true) {
        while (*p && std::isspace(static_cast<unsigned char>(*p))) ++p;
        if (!*p) break;
        char* end = nullptr;
        const double x = std::strtod(p, &end);
        if (end == p)
          bad(path_, what + ": '" + std::string(p, std::min<std::size_t>(std::strlen(p), 20)) +
                         "' is not a number");
        if (v.size() == count)
          bad(path_, what + ": more than the " + std::to_string(count) + " values its counts give");
        // As the binary encodings hold them: an integer type holds integers in its range.
        if (!type.floating) {
          const double top = std::ldexp(1.0, 8 * type.bytes - type.is_signed);
          const double bottom = type.is_signed ? -top : 0;
          // 64-bit maximums round up to 2^64 and 2^63 as doubles: the top is let in there.
          const bool below_top = type.bytes == 8 ? x <= top : x < top;
          if (!(x == std::floor(x) && x >= bottom && below_top))
            bad(path_, what + ": " + std::string(p, static_cast<std::size_t>(end - p)) +
                           " is not a value of type " + a.get("type"));
        }
        v.push_back(x);
        p = end;
      }
      if (v.size() != count)
        bad(path_, what + ": " + std::to_string(v.size()) + " values where its counts give " +
                       std::to_string(count) + " (truncated?)");
      return v;
    }
    if (count > std::numeric_limits<std::size_t>::max() / 8)
      bad(path_, what + ": more values than any file holds");
    const std::string bytes =
        vtk_xml::payload_bytes(path_, what, payload(a, what, format), encoding_,
                               count * static_cast<std::size_t>(type.bytes));
    std::vector<double> v(count);
    for (std::size_t i = 0; i < count; ++i) v[i] = decode(bytes.data() + i * type.bytes, type);
    return v;
  }

  // A string array's first string (SPACE); empty where it has none.
  std::string first_string(const DataArray& a) const {
    std::string s;
    const std::string format = a.get("format");
    if (format == "ascii") {
      for (const double c : numbers_any(a)) {
        if (c == 0) break;
        if (c > 0 && c < 128) s += static_cast<char>(c);
      }
      return s;
    }
    const std::string bytes = vtk_xml::payload_bytes(
        path_, "field array SPACE", payload(a, "field array SPACE", format), encoding_, 0, 4096);
    return bytes.substr(0, bytes.find('\0'));
  }

 private:
  std::vector<double> numbers_any(const DataArray& a) const {
    std::vector<double> v;
    const std::string text(a.content);
    const char* p = text.c_str();
    char* end = nullptr;
    for (double x = std::strtod(p, &end); end != p && v.size() < 4096; x = std::strtod(p, &end)) {
      v.push_back(x);
      p = end;
    }
    return v;
  }

  vtk_xml::Payload payload(const DataArray& a, const std::string& what,
                           const std::string& format) const {
    if (format == "binary") return {a.content, true};
    if (format != "appended")
      bad(path_, what + ": format '" + format + "' (VTK writes ascii, binary or appended)");
    if (!doc_.appended) bad(path_, what + ": appended, but the file has no <AppendedData>");
    const std::string offset = a.get("offset");
    char* end = nullptr;
    const unsigned long long at = std::strtoull(offset.c_str(), &end, 10);
    if (offset.empty() || *end != '\0' || at > doc_.appended->size())
      bad(path_, what + ": offset '" + offset + "' lies outside the appended data");
    if (doc_.appended_encoding != "raw" && doc_.appended_encoding != "base64")
      bad(path_,
          "appended data encoded as '" + doc_.appended_encoding + "' (VTK writes raw or base64)");
    return {doc_.appended->substr(static_cast<std::size_t>(at)),
            doc_.appended_encoding == "base64"};
  }

  double decode(const char* p, const BinaryType& t) const {
    unsigned char b[8];
    for (int i = 0; i < t.bytes; ++i)
      b[i] = static_cast<unsigned char>(p[encoding_.big_endian ? t.bytes - 1 - i : i]);
    return decode_binary(b, t);
  }

  const std::string& path_;
  const Document& doc_;
  vtk_xml::Encoding encoding_;
};

// `values_each`: the values one item holds at least (a point its three coordinates, a cell
// an offset and three indices).
long long count_attribute(const std::string& path, const Attributes& a, const std::string& key,
                          std::size_t file_bytes, int values_each) {
  const auto it = a.find(key);
  if (it == a.end()) return 0;
  char* end = nullptr;
  const long long n = std::strtoll(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0' || n < 0)
    bad(path, "<Piece> " + key + "=\"" + it->second + "\" is not a count");
  check_count(path, key, n, kMaxValuesPerByte * file_bytes / static_cast<std::size_t>(values_each),
              1);
  return n;
}

const DataArray& named(const std::string& path, const std::vector<DataArray>& arrays,
                       const std::string& name, const std::string& where) {
  for (const DataArray& a : arrays)
    if (a.get("Name") == name) return a;
  bad(path, where + " has no DataArray named '" + name + "'");
}

// The cells of a Polys or Strips element: per cell its point indices, local to the piece.
std::vector<std::vector<long long>> cells(const std::string& path, const Reader& r,
                                          const std::vector<DataArray>& arrays, long long n,
                                          long long points, const std::string& where,
                                          std::size_t file_bytes) {
  if (n == 0) return {};
  const auto offsets = r.numbers(named(path, arrays, "offsets", where), where + " offsets",
                                 static_cast<std::size_t>(n));
  const double most = static_cast<double>(kMaxValuesPerByte) * static_cast<double>(file_bytes);
  double previous = 0;
  // A cell has three corners at least (fewer make no triangle): checked here, before n cells
  // are built, so that the cell count is bounded by the connectivity the file holds.
  for (const double o : offsets) {
    if (!(o >= previous + 3 && o <= most) || o != std::floor(o))
      bad(path, where +
                    " offsets are not a sequence of cells of 3 corners or more the file "
                    "can hold");
    previous = o;
  }
  const auto connectivity = r.numbers(named(path, arrays, "connectivity", where),
                                      where + " connectivity", static_cast<std::size_t>(previous));
  std::vector<std::vector<long long>> out;
  out.reserve(static_cast<std::size_t>(n));
  std::size_t begin = 0;
  for (const double o : offsets) {
    std::vector<long long> cell;
    for (std::size_t i = begin; i < static_cast<std::size_t>(o); ++i) {
      const double v = connectivity[i];
      if (!(v >= 0 && v < static_cast<double>(points)) || v != std::floor(v))
        bad(path, where + " cell " + std::to_string(out.size()) + ": point index " +
                      std::to_string(v) + " is out of range [0, " + std::to_string(points) + ")");
      cell.push_back(static_cast<long long>(v));
    }
    begin = static_cast<std::size_t>(o);
    out.push_back(std::move(cell));
  }
  return out;
}

}  // namespace

TriangleSoup read_vtk_xml(const std::string& path, const std::string& text,
                          std::optional<CoordinateSpace>* space_tag) {
  const Document doc = vtk_xml::scan(path, text);
  if (!doc.vtk_file) bad(path, "no <VTKFile> element: not a VTK XML file");
  const auto type = doc.file.find("type");
  if (type == doc.file.end() || type->second != "PolyData")
    bad(path, "a VTK XML " +
                  (type == doc.file.end() ? std::string("file of no type") : type->second) +
                  " file, not PolyData (a surface model)");
  if (doc.pieces.empty()) bad(path, "no <Piece> in its <PolyData>");
  const Reader reader(path, doc);
  TriangleSoup mesh;
  int split = 0, turns = 0;
  long long skipped = 0;
  for (std::size_t p = 0; p < doc.pieces.size(); ++p) {
    const Piece& piece = doc.pieces[p];
    const std::string where = "piece " + std::to_string(p);
    const long long n = count_attribute(path, piece.attributes, "NumberOfPoints", text.size(), 3);
    const long long polys =
        count_attribute(path, piece.attributes, "NumberOfPolys", text.size(), 4);
    const long long strips =
        count_attribute(path, piece.attributes, "NumberOfStrips", text.size(), 4);
    skipped += count_attribute(path, piece.attributes, "NumberOfVerts", text.size(), 2) +
               count_attribute(path, piece.attributes, "NumberOfLines", text.size(), 3);
    // A count left out where its arrays are given would drop them unseen.
    for (const auto& [key, arrays] :
         {std::pair{"NumberOfPoints", &piece.points}, std::pair{"NumberOfPolys", &piece.polys},
          std::pair{"NumberOfStrips", &piece.strips}})
      if (!arrays->empty() && !piece.attributes.count(key))
        bad(path, where + " has arrays but no " + key);
    if (n == 0 && polys + strips > 0) bad(path, where + " has cells but no points");
    if (n == 0) continue;
    if (piece.points.empty())
      bad(path, where + " has " + std::to_string(n) + " points but no <Points>");
    const DataArray& points = piece.points.front();
    const std::string components = points.get("NumberOfComponents");
    if (!components.empty() && components != "3")
      bad(path, where + " points have " + components + " components, not 3");
    const auto xyz = reader.numbers(points, where + " points", static_cast<std::size_t>(3 * n));
    const long long base = static_cast<long long>(mesh.positions.size());
    for (long long i = 0; i < n; ++i)
      mesh.positions.push_back({xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]});
    auto shifted = [base](std::vector<long long> c) {
      for (long long& v : c) v += base;
      return c;
    };
    for (const auto& c : cells(path, reader, piece.polys, polys, n, where + " Polys", text.size()))
      add_polygon(mesh, shifted(c), path, where + " Polys", split);
    for (const auto& s :
         cells(path, reader, piece.strips, strips, n, where + " Strips", text.size()))
      add_strip(mesh, shifted(s), path, where + " Strips", split, turns);
  }
  if (space_tag) {
    *space_tag = std::nullopt;
    for (const DataArray& a : doc.field)
      if (a.get("Name") == "SPACE") {
        // A tag that cannot be read leaves the coordinates to --mesh-space, not the mesh refused.
        std::string s;
        try {
          s = reader.first_string(a);
        } catch (const InvalidInput& e) {
          logger()->warn("{}; its SPACE tag is ignored", e.what());
        }
        if (s == "LPS") *space_tag = CoordinateSpace::LPS;
        if (s == "RAS") *space_tag = CoordinateSpace::RAS;
      }
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  if (turns > 0) logger()->debug("{}: {} zero-area strip turns dropped", path, turns);
  if (skipped > 0) logger()->debug("{}: {} vertex and line cells skipped", path, skipped);
  return mesh;
}

}  // namespace refine::mesh_read_detail
