#pragma once
// Helpers shared by the mesh readers (mesh_read.cpp, mesh_read_vtk.cpp).
#include <string>
#include <vector>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"

namespace refine::mesh_read_detail {

[[noreturn]] inline void bad(const std::string& path, const std::string& what) {
  throw InvalidInput(path + ": " + what);
}

// Adds a polygon, fan-triangulating it; indices are checked here so that none is dropped.
inline void add_polygon(Mesh& mesh, const std::vector<long long>& poly, const std::string& path,
                        const std::string& where, int& polygons_split) {
  if (poly.size() < 3) bad(path, where + ": a face needs at least 3 vertices");
  for (long long i : poly)
    if (i < 0 || i >= static_cast<long long>(mesh.positions.size()))
      bad(path, where + ": vertex index " + std::to_string(i) + " is out of range [0, " +
                    std::to_string(mesh.positions.size()) + ")");
  if (poly.size() > 3) ++polygons_split;
  for (std::size_t k = 1; k + 1 < poly.size(); ++k)
    mesh.triangles.push_back(
        {static_cast<int>(poly[0]), static_cast<int>(poly[k]), static_cast<int>(poly[k + 1])});
}

inline void check_count(const std::string& path, const std::string& what, long long count,
                        std::size_t file_bytes, std::size_t min_bytes_each) {
  if (count < 0 || static_cast<unsigned long long>(count) * min_bytes_each > file_bytes + 16)
    bad(path,
        "header claims " + std::to_string(count) + " " + what + ", more than the file can hold");
}

// The legacy VTK polydata reader (ASCII and binary, file versions 4.2 and 5.1).
Mesh read_vtk_legacy(const std::string& path, const std::string& text);

}  // namespace refine::mesh_read_detail
