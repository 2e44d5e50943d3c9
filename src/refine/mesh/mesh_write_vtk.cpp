#include "refine/mesh/mesh_write_vtk.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "refine/mesh/text_writer.h"

namespace refine {
namespace {

// Legacy binary data is big-endian.
template <typename T>
void put_big_endian(std::ostream& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T); ++i) out.put(static_cast<char>(b[sizeof(T) - 1 - i]));
}

// FIELD arrays rather than SCALARS: VTK's legacy reader reads every FIELD array by default but
// only the first SCALARS.
void legacy_arrays(std::ostream& out, const char* kind, std::size_t count,
                   const std::vector<NamedArray>& arrays, bool binary) {
  if (arrays.empty()) return;
  out << kind << ' ' << count << "\nFIELD FieldData " << arrays.size() << '\n';
  for (const auto& a : arrays) {
    out << a.name << " 1 " << count << " double\n";
    if (binary) {
      for (double v : a.values) put_big_endian(out, v);
      out << '\n';
    } else {
      TextWriter text(out);
      for (double v : a.values) text << v << '\n';
      text.flush();
    }
  }
}

void xml_arrays(TextWriter& text, const char* tag, const std::vector<NamedArray>& arrays) {
  if (arrays.empty()) return;
  text << "      <" << tag << " Scalars=\"" << arrays.front().name << "\">\n";
  for (const auto& a : arrays) {
    text << "        <DataArray type=\"Float64\" Name=\"" << a.name << "\" format=\"ascii\">\n";
    for (double v : a.values) text << ' ' << v;
    text << "\n        </DataArray>\n";
  }
  text << "      </" << tag << ">\n";
}

}  // namespace

bool any_non_finite(const std::vector<NamedArray>& arrays) {
  for (const auto& a : arrays)
    for (double v : a.values)
      if (!std::isfinite(v)) return true;
  return false;
}

void write_vtk_legacy(std::ostream& out, const TriangleSoup& m, const MeshWriteOptions& o,
                      const char* space) {
  // VTK's legacy ASCII reader cannot read NaN ("nan" ends its parse): such files are binary.
  const bool binary = any_non_finite(o.vertex_arrays) || any_non_finite(o.triangle_arrays);
  // Slicer reads the coordinate system from the header line.
  out << "# vtk DataFile Version 4.2\nrefine-mesh SPACE=" << space << '\n'
      << (binary ? "BINARY" : "ASCII") << "\nDATASET POLYDATA\nPOINTS " << m.positions.size()
      << " double\n";
  if (binary) {
    for (const auto& p : m.positions)
      for (int a = 0; a < 3; ++a) put_big_endian(out, p[a]);
    out << "\nPOLYGONS " << m.triangles.size() << ' ' << 4 * m.triangles.size() << '\n';
    for (const auto& t : m.triangles)
      for (const std::int32_t x : {3, t[0], t[1], t[2]}) put_big_endian(out, x);
    out << '\n';
  } else {
    TextWriter text(out);
    for (const auto& p : m.positions) text << p.x << ' ' << p.y << ' ' << p.z << '\n';
    text << "POLYGONS " << m.triangles.size() << ' ' << 4 * m.triangles.size() << '\n';
    for (const auto& t : m.triangles) text << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    text.flush();
  }
  legacy_arrays(out, "POINT_DATA", m.positions.size(), o.vertex_arrays, binary);
  legacy_arrays(out, "CELL_DATA", m.triangles.size(), o.triangle_arrays, binary);
}

void write_vtk_xml(std::ostream& out, const TriangleSoup& m, const MeshWriteOptions& o,
                   const char* space) {
  TextWriter text(out);
  text << "<?xml version=\"1.0\"?>\n"
       << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">\n  <PolyData>\n";
  // Slicer's convention: a string array SPACE in the field data (ASCII strings are written
  // as their character codes, each string ending in 0).
  text << "    <FieldData>\n      <DataArray type=\"String\" Name=\"SPACE\" NumberOfTuples=\"1\" "
          "format=\"ascii\">\n       ";
  for (const char* c = space; *c; ++c) text << ' ' << static_cast<int>(*c);
  text << " 0\n      </DataArray>\n    </FieldData>\n";
  text << "    <Piece NumberOfPoints=\"" << m.positions.size() << "\" NumberOfPolys=\""
       << m.triangles.size() << "\">\n";
  xml_arrays(text, "PointData", o.vertex_arrays);
  xml_arrays(text, "CellData", o.triangle_arrays);
  text << "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" "
          "format=\"ascii\">\n";
  for (const auto& p : m.positions) text << "          " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  text << "        </DataArray>\n      </Points>\n      <Polys>\n"
       << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : m.triangles)
    text << "          " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  text << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" "
          "format=\"ascii\">\n         ";
  for (std::size_t f = 1; f <= m.triangles.size(); ++f) text << ' ' << 3 * f;
  text << "\n        </DataArray>\n      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  text.flush();
}

}  // namespace refine
