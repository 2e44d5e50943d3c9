#pragma once
// The per-vertex and per-triangle arrays written with the refined mesh (.vtk, .vtp, .ply).
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_io.h"
#include "refine/ops/edge_detector.h"

namespace refine {

// Vertex arrays: edge_strength; edge_status (EdgeStatus as a number) and held_back from the
// last ED; wall_thickness_mm where a thin wall was fitted anywhere; distance_moved unless
// `remeshed` (then vertex i of the input is not vertex i of the result). Triangle arrays:
// q_area and min_angle_deg. The refined mesh has no deleted elements (garbage-collected);
// `threads` as parallel_for's.
void add_output_arrays(MeshWriteOptions& options, const Mesh& refined,
                       const std::vector<Vec3>& input_positions,
                       const ScaleSpaceEdgeDetector& detector, bool remeshed, int threads);

}  // namespace refine
