#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <ostream>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/mesh/mesh_io.h"

namespace refine {
namespace {

// Enough digits that every coordinate reads back bit-identical.
constexpr int kDigits = std::numeric_limits<double>::max_digits10;

template <typename T>
void put(std::ostream& out, T v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));  // little-endian hosts only
}

void write_off(std::ostream& out, const Mesh& m) {
  out.precision(kDigits);
  out << "OFF\n" << m.positions.size() << ' ' << m.triangles.size() << " 0\n";
  for (const auto& p : m.positions) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (const auto& t : m.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
}

void write_obj(std::ostream& out, const Mesh& m) {
  out.precision(kDigits);
  out << "# refine-mesh\n";
  for (const auto& p : m.positions) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
  for (const auto& t : m.triangles)
    out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
}

void write_ply(std::ostream& out, const Mesh& m, bool binary) {
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\n"
      << "comment refine-mesh\n"
      << "element vertex " << m.positions.size() << "\n"
      << "property double x\nproperty double y\nproperty double z\n"
      << "element face " << m.triangles.size() << "\n"
      << "property list uchar int vertex_indices\nend_header\n";
  if (binary) {
    for (const auto& p : m.positions) {
      put(out, p.x);
      put(out, p.y);
      put(out, p.z);
    }
    for (const auto& t : m.triangles) {
      put<std::uint8_t>(out, 3);
      for (int c : t) put<std::int32_t>(out, c);
    }
  } else {
    out.precision(kDigits);
    for (const auto& p : m.positions) out << p.x << ' ' << p.y << ' ' << p.z << '\n';
    for (const auto& t : m.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
  }
}

void write_stl(std::ostream& out, const Mesh& m, bool binary) {
  auto normal_of = [&](const Triangle& t) {
    return normalized(
        cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
  };
  if (!binary) {
    out.precision(kDigits);
    out << "solid refine-mesh\n";
    for (const auto& t : m.triangles) {
      const Vec3 n = normal_of(t);
      out << " facet normal " << n.x << ' ' << n.y << ' ' << n.z << "\n  outer loop\n";
      for (int c : t) {
        const Vec3& p = m.positions[c];
        out << "   vertex " << p.x << ' ' << p.y << ' ' << p.z << '\n';
      }
      out << "  endloop\n endfacet\n";
    }
    out << "endsolid refine-mesh\n";
    return;
  }
  char header[80] = {};
  std::strncpy(header, "binary STL written by refine-mesh", sizeof(header) - 1);
  out.write(header, 80);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    const Vec3 n = normal_of(t);
    for (double v : {n.x, n.y, n.z}) put<float>(out, static_cast<float>(v));
    for (int c : t)
      for (int a = 0; a < 3; ++a) put<float>(out, static_cast<float>(m.positions[c][a]));
    put<std::uint16_t>(out, 0);
  }
}

}  // namespace

void write_mesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl")
    throw InvalidInput(path + ": unsupported output mesh format (use .off, .obj, .ply or .stl)");
  write_file_atomically(path, [&](std::ostream& out) {
    if (ext == ".off") write_off(out, mesh);
    if (ext == ".obj") write_obj(out, mesh);
    if (ext == ".ply") write_ply(out, mesh, options.binary);
    if (ext == ".stl") write_stl(out, mesh, options.binary);
  });
}

}  // namespace refine
