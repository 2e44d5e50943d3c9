#pragma once
// A mesh as a file holds it: positions and triangles by index, with no promise of being a
// manifold. Readers produce it; the repair (mesh_repair.h) and the checks (mesh_checks.h) act
// on it; Mesh::from_soup then builds the half-edge mesh the pipeline works on.
#include <array>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

using Triangle = std::array<int, 3>;

struct TriangleSoup {
  std::vector<Vec3> positions;      // world millimetres (LPS)
  std::vector<Triangle> triangles;  // counter-clockwise seen from outside
};

// Adds `part`'s vertices and triangles after `into`'s (several objects in one mesh).
inline void append(TriangleSoup& into, const TriangleSoup& part) {
  const int base = static_cast<int>(into.positions.size());
  into.positions.insert(into.positions.end(), part.positions.begin(), part.positions.end());
  for (Triangle t : part.triangles) {
    for (int& c : t) c += base;
    into.triangles.push_back(t);
  }
}

}  // namespace refine
