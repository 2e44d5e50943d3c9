#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <vector>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/mesh_write_vtk.h"
#include "refine/mesh/text_writer.h"

namespace refine {
namespace {

// Little-endian values gathered into 64 KB blocks: one stream write a value took 1.5 s of a
// 5M-triangle PLY's 4.7 s.
class BinaryBlocks {
 public:
  explicit BinaryBlocks(std::ostream& out) : out_(out) { bytes_.reserve(kBlock + 64); }
  ~BinaryBlocks() { flush(); }
  template <typename T>
  void put(T v) {  // little-endian hosts only
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
    if (bytes_.size() >= kBlock) flush();
  }
  void flush() {
    out_.write(bytes_.data(), static_cast<std::streamsize>(bytes_.size()));
    bytes_.clear();
  }

 private:
  static constexpr std::size_t kBlock = std::size_t{1} << 16;
  std::ostream& out_;
  std::vector<char> bytes_;
};

void write_off(std::ostream& out, const TriangleSoup& m, const char* space) {
  TextWriter text(out);
  text << "OFF\n# refine-mesh SPACE=" << space << "\n"
       << m.positions.size() << ' ' << m.triangles.size() << " 0\n";
  for (const auto& p : m.positions) text << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (const auto& t : m.triangles) text << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  text.flush();
}

void write_obj(std::ostream& out, const TriangleSoup& m, const char* space) {
  TextWriter text(out);
  text << "# refine-mesh SPACE=" << space << "\n";
  for (const auto& p : m.positions) text << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (const auto& t : m.triangles)
    text << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  text.flush();
}

void write_ply(std::ostream& out, const TriangleSoup& m, const MeshWriteOptions& o,
               const char* space) {
  const bool binary =
      o.binary || any_non_finite(o.vertex_arrays) || any_non_finite(o.triangle_arrays);
  auto properties = [&](const std::vector<NamedArray>& arrays) {
    for (const auto& a : arrays) out << "property float " << a.name << "\n";
    if (!arrays.empty()) out << "property float quality\n";
  };
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment refine-mesh SPACE=" << space << "\n"
      << "element vertex " << m.positions.size() << "\n"
      << "property double x\nproperty double y\nproperty double z\n";
  properties(o.vertex_arrays);
  out << "element face " << m.triangles.size() << "\n"
      << "property list uchar int vertex_indices\n";
  properties(o.triangle_arrays);
  out << "end_header\n";
  // The values of element i: each array, then the first again as `quality`.
  auto values = [](const std::vector<NamedArray>& arrays, std::size_t i, auto&& emit) {
    for (const auto& a : arrays) emit(static_cast<float>(a.values[i]));
    if (!arrays.empty()) emit(static_cast<float>(arrays.front().values[i]));
  };
  if (binary) {
    BinaryBlocks bytes(out);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const auto& p = m.positions[i];
      bytes.put(p.x);
      bytes.put(p.y);
      bytes.put(p.z);
      values(o.vertex_arrays, i, [&](float x) { bytes.put(x); });
    }
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      bytes.put<std::uint8_t>(3);
      for (int c : m.triangles[f]) bytes.put<std::int32_t>(c);
      values(o.triangle_arrays, f, [&](float x) { bytes.put(x); });
    }
  } else {
    TextWriter text(out);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const auto& p = m.positions[i];
      text << p.x << ' ' << p.y << ' ' << p.z;
      values(o.vertex_arrays, i, [&](float x) { text << ' ' << x; });
      text << '\n';
    }
    for (std::size_t f = 0; f < m.triangles.size(); ++f) {
      const auto& t = m.triangles[f];
      text << "3 " << t[0] << ' ' << t[1] << ' ' << t[2];
      values(o.triangle_arrays, f, [&](float x) { text << ' ' << x; });
      text << '\n';
    }
    text.flush();
  }
}

void write_stl(std::ostream& out, const TriangleSoup& m, bool binary, const char* space) {
  auto normal_of = [&](const Triangle& t) {
    return normalized(
        cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
  };
  if (!binary) {
    TextWriter text(out);
    text << "solid refine-mesh SPACE=" << space << "\n";
    for (const auto& t : m.triangles) {
      const Vec3 n = normal_of(t);
      text << " facet normal " << n.x << ' ' << n.y << ' ' << n.z << "\n  outer loop\n";
      for (int c : t) {
        const Vec3& p = m.positions[c];
        text << "   vertex " << p.x << ' ' << p.y << ' ' << p.z << '\n';
      }
      text << "  endloop\n endfacet\n";
    }
    text << "endsolid refine-mesh\n";
    text.flush();
    return;
  }
  char header[80] = {};
  std::snprintf(header, sizeof header, "binary STL written by refine-mesh SPACE=%s", space);
  out.write(header, 80);
  BinaryBlocks bytes(out);
  bytes.put<std::uint32_t>(static_cast<std::uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    const Vec3 n = normal_of(t);
    for (double v : {n.x, n.y, n.z}) bytes.put<float>(static_cast<float>(v));
    for (int c : t)
      for (int a = 0; a < 3; ++a) bytes.put<float>(static_cast<float>(m.positions[c][a]));
    bytes.put<std::uint16_t>(0);
  }
}

}  // namespace

void write_mesh(const TriangleSoup& lps_mesh, const std::string& path,
                const MeshWriteOptions& options) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl" && ext != ".vtk" &&
      ext != ".vtp")
    throw InvalidInput(
        path + ": unsupported output mesh format (use .off, .obj, .ply, .stl, .vtk or .vtp)");
  for (const auto* arrays : {&options.vertex_arrays, &options.triangle_arrays})
    for (const auto& a : *arrays)
      if (a.values.size() != (arrays == &options.vertex_arrays ? lps_mesh.positions.size()
                                                               : lps_mesh.triangles.size()))
        throw NumericalError(path + ": array " + a.name + " does not match the mesh");
  TriangleSoup mesh = lps_mesh;
  convert_space(mesh.positions, CoordinateSpace::LPS, options.space);
  const char* space = space_name(options.space);
  write_file_atomically(path, [&](std::ostream& out) {
    if (ext == ".off") write_off(out, mesh, space);
    if (ext == ".obj") write_obj(out, mesh, space);
    if (ext == ".ply") write_ply(out, mesh, options, space);
    if (ext == ".stl") write_stl(out, mesh, options.binary, space);
    if (ext == ".vtk") write_vtk_legacy(out, mesh, options, space);
    if (ext == ".vtp") write_vtk_xml(out, mesh, options, space);
  });
}

void write_mesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options) {
  write_mesh(mesh.to_soup(), path, options);
}

}  // namespace refine
