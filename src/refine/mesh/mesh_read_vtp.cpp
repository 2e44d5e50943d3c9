// VTK XML PolyData (.vtp), as vtkXMLPolyDataWriter writes models (3D Slicer, ParaView, VTK and
// refine-mesh itself): every piece's Points and Polys, Strips converted (their zero-area turns
// dropped), Verts and Lines skipped; arrays in ASCII, inline base64 or appended raw or base64
// data, uncompressed or zlib-compressed (vtk_xml_payload.h). The field-data string array SPACE
// is 3D Slicer's coordinate tag. A structure only this far is read: a small scanner of the
// XML up to the appended data, which may hold any bytes.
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
#include "refine/mesh/vtk_xml_payload.h"

namespace refine::mesh_read_detail {
namespace {

using Attributes = std::map<std::string, std::string>;

struct DataArray {
  Attributes attributes;
  std::string_view content;  // between the start tag and the next tag
  std::string get(const std::string& key) const {
    const auto it = attributes.find(key);
    return it == attributes.end() ? std::string() : it->second;
  }
};

struct Piece {
  Attributes attributes;
  std::vector<DataArray> points, polys, strips;
  int verts_and_lines = 0;
};

struct Document {
  Attributes file;  // the VTKFile element's
  std::vector<Piece> pieces;
  std::vector<DataArray> field;              // FieldData arrays
  std::optional<std::string_view> appended;  // after AppendedData's '_'
  std::string appended_encoding;
};

// The elements up to the appended data, with where each DataArray sits.
Document scan(const std::string& path, const std::string& text) {
  Document doc;
  std::vector<std::string> open;  // element names from the root
  std::size_t pos = 0;
  auto in = [&](const char* name) {
    return std::find(open.begin(), open.end(), name) != open.end();
  };
  auto skip_space = [&] {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
  };
  while ((pos = text.find('<', pos)) != std::string::npos) {
    if (text.compare(pos, 4, "<!--") == 0 || text.compare(pos, 2, "<?") == 0) {
      const bool comment = text[pos + 1] == '!';
      const std::size_t end = text.find(comment ? "-->" : "?>", pos);
      if (end == std::string::npos) bad(path, "an XML comment or declaration never ends");
      pos = end + 2;
      continue;
    }
    ++pos;
    const bool closing = pos < text.size() && text[pos] == '/';
    if (closing) ++pos;
    const std::size_t name_begin = pos;
    while (pos < text.size() && (std::isalnum(static_cast<unsigned char>(text[pos])) ||
                                 text[pos] == '_' || text[pos] == ':'))
      ++pos;
    const std::string name = text.substr(name_begin, pos - name_begin);
    if (name.empty()) bad(path, "'<' that starts no XML element at byte " + std::to_string(pos));
    Attributes attributes;
    bool empty_element = false;
    while (true) {
      skip_space();
      if (pos >= text.size()) bad(path, "XML element <" + name + "> never ends (truncated?)");
      if (text[pos] == '>') break;
      if (text.compare(pos, 2, "/>") == 0) {
        empty_element = true;
        ++pos;
        break;
      }
      const std::size_t key_begin = pos;
      while (pos < text.size() && text[pos] != '=' &&
             !std::isspace(static_cast<unsigned char>(text[pos])) && text[pos] != '>')
        ++pos;
      const std::string key = text.substr(key_begin, pos - key_begin);
      skip_space();
      if (pos >= text.size() || text[pos] != '=')
        bad(path, "XML attribute '" + key + "' of <" + name + "> has no value");
      ++pos;
      skip_space();
      const char quote = pos < text.size() ? text[pos] : '\0';
      const std::size_t end =
          quote == '"' || quote == '\'' ? text.find(quote, pos + 1) : std::string::npos;
      if (end == std::string::npos)
        bad(path, "XML attribute '" + key + "' of <" + name + "> has no quoted value");
      attributes[key] = text.substr(pos + 1, end - pos - 1);
      pos = end + 1;
    }
    ++pos;  // past '>'
    if (closing) {
      if (open.empty() || open.back() != name)
        bad(path, "XML element </" + name + "> closes " +
                      (open.empty() ? std::string("nothing") : "<" + open.back() + ">"));
      open.pop_back();
      continue;
    }
    if (name == "VTKFile") doc.file = attributes;
    if (name == "Piece" && in("PolyData")) doc.pieces.push_back({attributes, {}, {}, {}, 0});
    if ((name == "Verts" || name == "Lines") && !doc.pieces.empty())
      ++doc.pieces.back().verts_and_lines;
    if (name == "AppendedData") {
      const std::size_t mark = text.find('_', pos);
      if (mark == std::string::npos) bad(path, "<AppendedData> has no '_' before its data");
      doc.appended = std::string_view(text).substr(mark + 1);
      doc.appended_encoding = attributes.count("encoding") ? attributes["encoding"] : "raw";
      return doc;
    }
    // VTK writes string arrays (the field data's SPACE) as <Array>.
    if (name == "DataArray" || name == "Array") {
      const std::size_t next = std::min(text.find('<', pos), text.size());
      DataArray a{attributes, empty_element ? std::string_view()
                                            : std::string_view(text).substr(pos, next - pos)};
      if (in("FieldData")) doc.field.push_back(a);
      if (!doc.pieces.empty() && !in("PointData") && !in("CellData")) {
        if (in("Points")) doc.pieces.back().points.push_back(a);
        if (in("Polys")) doc.pieces.back().polys.push_back(a);
        if (in("Strips")) doc.pieces.back().strips.push_back(a);
      }
    }
    if (!empty_element) open.push_back(name);
  }
  return doc;
}

struct ValueType {
  int bytes = 0;
  enum Kind { Signed, Unsigned, Float } kind = Signed;
};

ValueType value_type(const std::string& path, const std::string& what, const std::string& name) {
  static const std::map<std::string, ValueType> types = {
      {"Int8", {1, ValueType::Signed}},   {"UInt8", {1, ValueType::Unsigned}},
      {"Int16", {2, ValueType::Signed}},  {"UInt16", {2, ValueType::Unsigned}},
      {"Int32", {4, ValueType::Signed}},  {"UInt32", {4, ValueType::Unsigned}},
      {"Int64", {8, ValueType::Signed}},  {"UInt64", {8, ValueType::Unsigned}},
      {"Float32", {4, ValueType::Float}}, {"Float64", {8, ValueType::Float}}};
  const auto it = types.find(name);
  if (it == types.end())
    bad(path, what + ": data type '" + name + "' is not a VTK XML number type");
  return it->second;
}

class Reader {
 public:
  Reader(const std::string& path, const Document& doc) : path_(path), doc_(doc) {
    const std::string order = get(doc.file, "byte_order");
    encoding_.big_endian = order == "BigEndian";
    const std::string header = get(doc.file, "header_type");
    if (!header.empty() && header != "UInt32" && header != "UInt64")
      bad(path, "header_type '" + header + "' (VTK writes UInt32 or UInt64)");
    encoding_.header_bytes = header == "UInt64" ? 8 : 4;
    const std::string compressor = get(doc.file, "compressor");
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
        v.push_back(x);
        p = end;
      }
      if (v.size() != count)
        bad(path_, what + ": " + std::to_string(v.size()) + " values where its counts give " +
                       std::to_string(count) + " (truncated?)");
      return v;
    }
    const ValueType type = value_type(path_, what, a.get("type"));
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
  static std::string get(const Attributes& a, const std::string& key) {
    const auto it = a.find(key);
    return it == a.end() ? std::string() : it->second;
  }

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

  double decode(const char* p, const ValueType& t) const {
    unsigned char b[8];
    for (int i = 0; i < t.bytes; ++i)
      b[i] = static_cast<unsigned char>(p[encoding_.big_endian ? t.bytes - 1 - i : i]);
    std::uint64_t u = 0;
    std::memcpy(&u, b, static_cast<std::size_t>(t.bytes));  // little-endian host (x86, arm64)
    if (t.kind == ValueType::Float) {
      if (t.bytes == 4) {
        float f;
        std::memcpy(&f, b, 4);
        return f;
      }
      double d;
      std::memcpy(&d, b, 8);
      return d;
    }
    if (t.kind == ValueType::Unsigned) return static_cast<double>(u);
    const int shift = 64 - 8 * t.bytes;  // sign-extend
    return static_cast<double>(static_cast<std::int64_t>(u << shift) >> shift);
  }

  const std::string& path_;
  const Document& doc_;
  vtk_xml::Encoding encoding_;
};

long long count_attribute(const std::string& path, const Attributes& a, const std::string& key,
                          std::size_t file_bytes) {
  const auto it = a.find(key);
  if (it == a.end()) return 0;
  char* end = nullptr;
  const long long n = std::strtoll(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0' || n < 0)
    bad(path, "<Piece> " + key + "=\"" + it->second + "\" is not a count");
  // A compressed array holds at most ~1000 values per byte of file (zlib's largest ratio).
  check_count(path, key, n / 1024, file_bytes, 1);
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
                                          long long points, const std::string& where) {
  if (n == 0) return {};
  const auto offsets = r.numbers(named(path, arrays, "offsets", where), where + " offsets",
                                 static_cast<std::size_t>(n));
  double previous = 0;
  for (const double o : offsets) {
    if (!(o >= previous) || o != std::floor(o))
      bad(path, where + " offsets are not a rising sequence of counts");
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
  const Document doc = scan(path, text);
  if (doc.file.empty()) bad(path, "no <VTKFile> element: not a VTK XML file");
  const auto type = doc.file.find("type");
  if (type == doc.file.end() || type->second != "PolyData")
    bad(path, "a VTK XML " +
                  (type == doc.file.end() ? std::string("file of no type") : type->second) +
                  " file, not PolyData (a surface model)");
  if (doc.pieces.empty()) bad(path, "no <Piece> in its <PolyData>");
  const Reader reader(path, doc);
  TriangleSoup mesh;
  int split = 0, turns = 0, skipped = 0;
  for (std::size_t p = 0; p < doc.pieces.size(); ++p) {
    const Piece& piece = doc.pieces[p];
    const std::string where = "piece " + std::to_string(p);
    const long long n = count_attribute(path, piece.attributes, "NumberOfPoints", text.size());
    const long long polys = count_attribute(path, piece.attributes, "NumberOfPolys", text.size());
    const long long strips = count_attribute(path, piece.attributes, "NumberOfStrips", text.size());
    skipped += piece.verts_and_lines;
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
    for (const auto& c : cells(path, reader, piece.polys, polys, n, where + " Polys"))
      add_polygon(mesh, shifted(c), path, where + " Polys", split);
    for (const auto& s : cells(path, reader, piece.strips, strips, n, where + " Strips")) {
      for (std::size_t i = 0; i + 2 < s.size(); ++i) {
        if (s[i] == s[i + 1] || s[i + 1] == s[i + 2] || s[i] == s[i + 2]) {
          ++turns;  // a strip's turn: zero area, no triangle
          continue;
        }
        // Alternate the order to keep the orientation.
        add_polygon(mesh,
                    shifted(i % 2 ? std::vector<long long>{s[i + 1], s[i], s[i + 2]}
                                  : std::vector<long long>{s[i], s[i + 1], s[i + 2]}),
                    path, where + " Strips", split);
      }
    }
  }
  if (space_tag) {
    *space_tag = std::nullopt;
    for (const DataArray& a : doc.field)
      if (a.get("Name") == "SPACE") {
        const std::string s = reader.first_string(a);
        if (s == "LPS") *space_tag = CoordinateSpace::LPS;
        if (s == "RAS") *space_tag = CoordinateSpace::RAS;
      }
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  if (turns > 0) logger()->debug("{}: {} zero-area strip turns dropped", path, turns);
  if (skipped > 0) logger()->debug("{}: vertex and line cells skipped", path);
  return mesh;
}

}  // namespace refine::mesh_read_detail
