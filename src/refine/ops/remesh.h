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
#include <vector>

namespace refine {

class Mesh;

struct RemeshParams {
  double target_edge_mm = 0;  // required, > 0
  // Adaptive sizing: > 0 bounds the distance (mm) between each triangle and the curved
  // surface through its corners, from the normal curvature kappa along its edges (an
  // equilateral triangle's centroid lies L^2 kappa / 6 off), so edges shrink where the
  // surface bends: the target at a vertex is min(target_edge_mm, sqrt(6 max_deviation /
  // kappa)) over its edges, at least a quarter of target_edge_mm, graded so that it grows
  // by at most a quarter of the distance between neighbours.
  double max_deviation_mm = 0;
  double max_normal_change_deg = 30;
  double min_q_area = 0.2;
  // A collapse whose surviving triangles would cross another part of the mesh is not made
  // (splits keep the geometry as it is).
  bool prevent_crossings = true;
  // > 0: after the splits, tubes whose loop of three edges is shorter than this (mm) are cut
  // and closed (handle_cut.h): a topology change, counted in the mesh.
  double max_handle_perimeter_mm = 0;
  // > 0: only the loops with a corner on a triangle whose smallest angle is under this.
  double cut_handles_at_angles_under_deg = 0;
};

struct RemeshStats {
  int splits = 0, collapses = 0;
  int refused_crossing = 0;  // collapses not made because they would make triangles cross
  int handles_cut = 0;
  int vertices_before = 0, vertices_after = 0;
};

RemeshStats remesh_resolution(Mesh& mesh, const RemeshParams& params);

// Mean edge length (mm) of the mesh.
double mean_edge_length(const Mesh& mesh);

// The per-vertex target edge lengths adaptive sizing uses (see RemeshParams).
std::vector<double> adaptive_edge_targets(const Mesh& mesh, const RemeshParams& params);

}  // namespace refine
