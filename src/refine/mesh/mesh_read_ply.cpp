// PLY meshes: ASCII and binary (little or big endian), any element and property layout;
// counts are checked against the file size before anything is allocated.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>

#include "refine/core/log.h"
#include "refine/mesh/mesh_read_detail.h"

namespace refine::mesh_read_detail {
namespace {

// The binary types, each its size in bytes.
enum class PlyType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

struct PlyProperty {
  std::string name, type, list_count_type;  // list_count_type empty for scalars
  // Binary only: `type` and `list_count_type` decoded once by parse_header, not per value.
  PlyType type_code = PlyType::Float32, count_code = PlyType::UInt8;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

PlyType ply_type(const std::string& path, const std::string& t) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::UInt8},
      {"uint8", PlyType::UInt8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::UInt16},  {"uint16", PlyType::UInt16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::UInt32},     {"uint32", PlyType::UInt32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  const auto it = types.find(t);
  if (it == types.end()) bad(path, "PLY property type '" + t + "' is unknown");
  return it->second;
}

int ply_type_size(PlyType t) {
  switch (t) {
    case PlyType::Int8:
    case PlyType::UInt8:
      return 1;
    case PlyType::Int16:
    case PlyType::UInt16:
      return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      break;
  }
  return 8;
}

class PlyBinaryCursor {
 public:
  PlyBinaryCursor(const std::string& path, const std::string& data, std::size_t pos, bool swap)
      : path_(path), data_(data), pos_(pos), swap_(swap) {}
  double read(PlyType type) {
    const int n = ply_type_size(type);
    if (pos_ + n > data_.size()) bad(path_, "binary data ends early (truncated file)");
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    if (swap_) std::reverse(b, b + n);
    switch (type) {
      case PlyType::Int8:
        return static_cast<std::int8_t>(b[0]);
      case PlyType::UInt8:
        return b[0];
      case PlyType::Int16:
        return as<std::int16_t>(b);
      case PlyType::UInt16:
        return as<std::uint16_t>(b);
      case PlyType::Int32:
        return as<std::int32_t>(b);
      case PlyType::UInt32:
        return as<std::uint32_t>(b);
      case PlyType::Float32:
        return as<float>(b);
      case PlyType::Float64:
        break;
    }
    return as<double>(b);
  }

  std::size_t position() const { return pos_; }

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

// The header: format, elements with their properties, and where the data starts.
struct PlyHeader {
  std::string format;
  std::vector<PlyElement> elements;
  std::size_t data_start = 0;
};

// `file_size`: the whole file's (text may hold only its first chunks).
PlyHeader parse_header(const std::string& path, const std::string& text, std::uintmax_t file_size) {
  if (text.rfind("ply", 0) != 0) bad(path, "not a PLY file (must start with 'ply')");
  const std::size_t header_end = text.find("end_header");
  if (header_end == std::string::npos || header_end > (1u << 20))
    bad(path, "PLY header has no 'end_header' line");
  PlyHeader out;
  std::size_t data_start = text.find('\n', header_end);
  out.data_start = data_start == std::string::npos ? text.size() : data_start + 1;
  const AsciiLines header = split_lines(text.substr(0, header_end));
  std::vector<PlyElement>& elements = out.elements;
  for (std::size_t li = 1; li < header.tokens.size(); ++li) {
    const auto& t = header.tokens[li];
    if (t[0] == "format" && t.size() >= 2) {
      out.format = t[1];
    } else if (t[0] == "element" && t.size() >= 3) {
      PlyElement e;
      e.name = t[1];
      e.count = to_integer(path, header.line_numbers[li], t[2]);
      check_count(path, e.name + " elements", e.count, file_size, 1);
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
  if (out.format != "ascii" && out.format != "binary_little_endian" &&
      out.format != "binary_big_endian")
    bad(path, "PLY format '" + out.format + "' is unknown");
  if (out.format != "ascii")  // each binary value's type, decoded once here
    for (PlyElement& e : elements)
      for (PlyProperty& p : e.properties) {
        if (!p.list_count_type.empty()) p.count_code = ply_type(path, p.list_count_type);
        p.type_code = ply_type(path, p.type);
      }
  return out;
}

}  // namespace

TriangleSoup read_ply(const std::string& path, const std::string& text) {
  const PlyHeader parsed = parse_header(path, text, text.size());
  const std::string& format = parsed.format;
  const std::vector<PlyElement>& elements = parsed.elements;
  const std::size_t data_start = parsed.data_start;
  TriangleSoup mesh;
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

  // One decoder for both encodings; `next(property, field)` supplies the record's numbers and
  // `where()` names the record for a message.
  enum class Field { Count, Index, Value };
  std::vector<long long> poly;
  auto decode = [&](const PlyElement& e, auto&& where, auto&& next) {
    const bool is_face = e.name == "face", is_vertex = e.name == "vertex";
    Vec3 p;
    poly.clear();
    for (const auto& prop : e.properties) {
      if (!prop.list_count_type.empty()) {
        const double n = next(prop, Field::Count);
        // A float or double count may be NaN or fractional: only whole counts are lengths.
        if (!(n >= 0 && n <= 1e6 && std::floor(n) == n)) {
          std::ostringstream m;
          m << where() << ": PLY list length " << n << " in element " << e.name
            << " is not an integer from 0 to 1000000";
          bad(path, m.str());
        }
        for (int j = 0; j < static_cast<int>(n); ++j) {
          const double idx = next(prop, Field::Index);
          if (!is_face) continue;
          if (!(std::floor(idx) == idx && std::abs(idx) < 9e18))
            bad(path, where() + ": vertex index " + std::to_string(idx) + " is not an integer");
          poly.push_back(static_cast<long long>(idx));
        }
      } else {
        const double v = next(prop, Field::Value);
        if (is_vertex) {
          if (prop.name == "x") p.x = v;
          if (prop.name == "y") p.y = v;
          if (prop.name == "z") p.z = v;
        }
      }
    }
    if (is_vertex) mesh.positions.push_back(p);
    if (is_face) add_polygon(mesh, poly, path, where, split);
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
        const auto where = [&] { return "line " + std::to_string(ln); };
        decode(e, where, [&](const PlyProperty&, Field field) {
          if (k >= t.size()) bad(path, where() + ": too few values");
          const std::string& tok = t[k++];
          return field != Field::Value ? static_cast<double>(to_integer(path, ln, tok))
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
        decode(
            e, [&] { return "face " + std::to_string(r); },
            [&](const PlyProperty& prop, Field field) {
              return cur.read(field == Field::Count ? prop.count_code : prop.type_code);
            });
    // A few bytes of padding (a line end) are harmless; more mean the header does not
    // describe the file (a sparse or padded file would otherwise be read whole and accepted).
    if (text.size() > cur.position() + 16)
      bad(path, std::to_string(text.size() - cur.position()) +
                    " bytes follow the last element the header declares");
  }
  if (split > 0) logger()->warn("{}: {} polygon faces fan-triangulated", path, split);
  return mesh;
}

std::optional<std::uintmax_t> ply_binary_data_bound(const std::string& path,
                                                    const std::string& text,
                                                    std::uintmax_t file_size) {
  if (text.find("end_header") == std::string::npos) return std::nullopt;
  const PlyHeader h = parse_header(path, text, file_size);
  if (h.format == "ascii") return std::nullopt;
  // Each record's largest size: a list holds at most what its count type can say, and never
  // more than the reader's 1000000 entries.
  auto longest_list = [](PlyType count_type) -> double {
    switch (count_type) {
      case PlyType::UInt8:
        return 255;
      case PlyType::Int8:
        return 127;
      case PlyType::UInt16:
        return 65535;
      case PlyType::Int16:
        return 32767;
      default:
        return 1e6;
    }
  };
  double bytes = static_cast<double>(h.data_start);
  for (const PlyElement& e : h.elements) {
    double record = 0;
    for (const PlyProperty& p : e.properties)
      record += p.list_count_type.empty()
                    ? ply_type_size(p.type_code)
                    : ply_type_size(p.count_code) +
                          longest_list(p.count_code) * ply_type_size(p.type_code);
    bytes += record * static_cast<double>(e.count);
  }
  return bytes >= 1.8e19 ? std::numeric_limits<std::uintmax_t>::max()
                         : static_cast<std::uintmax_t>(bytes);
}

}  // namespace refine::mesh_read_detail
