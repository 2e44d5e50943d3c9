#pragma once
// The mesh as every module exchanges it: an indexed triangle list in world millimetres (LPS).
// Operators that need half-edge connectivity (edge swapping) build an OpenMesh structure from
// it internally, which keeps OpenMesh's templates out of the other translation units.
#include <array>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

using Triangle = std::array<int, 3>;

struct Mesh {
  std::vector<Vec3> positions;
  std::vector<Triangle> triangles;  // counter-clockwise seen from outside
};

}  // namespace refine
