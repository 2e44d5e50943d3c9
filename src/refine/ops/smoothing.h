#pragma once
// S_L and S_C of METHOD.md section 2, both Jacobi: all new positions are computed from the
// old ones, then applied. Boundary vertices of an open mesh stay fixed; the vertices of a cap
// where the scan cuts the object move within the cap's plane (on a seam between two of the
// box's faces they stay).
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class Mesh;

enum class SmoothingKind {
  Laplacian,  // S_L: v' = mean of the neighbours. Shrinks, can invert triangles.
  Centroid,   // S_C: v' = v/3 + 2/3 S_L(v), the mean of the surrounding triangle centroids.
  // S_T: the S_C move projected onto the vertex's tangent plane (area-weighted normal), so
  // that improving the triangles does not pull the vertex across the edge surface; ED stays
  // the one step that moves vertices across it.
  Tangential,
};

struct SmoothingParams {
  SmoothingKind kind = SmoothingKind::Centroid;
  int threads = 0;  // 0 = all cores; results do not depend on it
  // Moves that would make triangles cross are held back (see crossing_guard.h).
  bool prevent_crossings = true;
};

struct SmoothingStats {
  double mean_move_mm = 0, max_move_mm = 0;
  int inverted = 0;   // triangles this step folded over (see count_inverted_triangles)
  int held_back = 0;  // vertices that moved less than proposed, so that no triangles cross
};

// One smoothing step. If `travel` is given (one entry per vertex) each vertex's displacement
// is added to it, so that a caller can bound the travel since the last edge detection.
// `targets`, if given, are smoothing_targets(mesh, params) already computed by the caller.
SmoothingStats smooth(Mesh& mesh, const SmoothingParams& params,
                      std::vector<double>* travel = nullptr,
                      const std::vector<Vec3>* targets = nullptr);

// The displacements one step would make, without applying it.
std::vector<Vec3> smoothing_targets(const Mesh& mesh, const SmoothingParams& params);

}  // namespace refine
