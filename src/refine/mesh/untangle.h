#pragma once
// Inputs that cross themselves (decimated or smoothed iso-surfaces, sheets split apart at a
// non-manifold edge): every step of the pipeline keeps such crossings from growing, and this
// removes what it can before the first step. The vertices of crossing triangles step half way
// toward the centroid of their one-ring (the crossing guard holding back any step that would
// make a new crossing), as long as the count falls; no vertex ends farther than
// `max_move_mm` from where it started.
#include <utility>
#include <vector>

namespace refine {

class Mesh;

struct UntangleStats {
  int before = 0, after = 0;  // crossing triangle pairs
  int moved_vertices = 0;
  int steps = 0;
};

// `pairs`: the mesh's crossing pairs as crossing_pairs (mesh_checks.h) gives them; the caller
// has them already, from counting.
UntangleStats untangle(Mesh& mesh, double max_move_mm, int threads,
                       std::vector<std::pair<int, int>> pairs);

}  // namespace refine
