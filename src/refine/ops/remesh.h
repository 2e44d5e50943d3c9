#pragma once
// RM: resolution control, the paper's "future work". One pass of Botsch and Kobbelt's
// isotropic remeshing steps that change the vertex count: split every edge longer than 4/3
// of the target length at its midpoint, then collapse every edge shorter than 4/5 of it.
// Swaps (ES), tangential smoothing (S_T) and edge detection (ED, which puts the new
// vertices on the edge) are the protocol's other steps.
//
// A collapse is refused when it would change the topology (OpenMesh's link condition), make
// an edge longer than 4/3 of the target (the split would undo it), turn a surrounding
// triangle by more than `max_normal_change_deg` (a fold-over), or leave a triangle worse
// than `min_q_area` or than the worst triangle it replaces.
#include "refine/mesh/mesh.h"

namespace refine {

struct RemeshParams {
  double target_edge_mm = 0;  // required, > 0
  double max_normal_change_deg = 30;
  double min_q_area = 0.2;
};

struct RemeshStats {
  int splits = 0, collapses = 0;
  int vertices_before = 0, vertices_after = 0;
};

RemeshStats remesh_resolution(Mesh& mesh, const RemeshParams& params);

// Mean edge length (mm) of the mesh.
double mean_edge_length(const Mesh& mesh);

}  // namespace refine
