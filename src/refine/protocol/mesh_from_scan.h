#pragma once
// Starting without a mesh: the inside-mask of a threshold (or of one label of a label map)
// under topology control (cavities filled, closing, opening: mask/topology_control.h), its
// iso-surface made a closed 2-manifold by marching tetrahedra, then coarsened to the target
// edge length by the remeshing operators before the protocol refines it.
#include "refine/mask/topology_control.h"
#include "refine/volume/volume.h"

namespace refine {

class Mesh;

struct ScanMeshParams {
  double threshold = 0;
  bool inside_below = false;         // inside: values <= threshold (dark objects)
  bool keep_all_components = false;  // default: the largest one only
  double target_edge_mm = 0;         // required, > 0
  TopologyControlParams topology;    // its threads are `threads`
  int threads = 0;
  // false: a first coarsening pass that made triangles cross is made again with the checks at
  // once, without untangling it (see first_pass_crossings).
  bool untangle_first_pass = true;
  // The first ED's region of capture D (mm): untangling moves no vertex farther than it or a
  // target edge. 0: a target edge.
  double capture_mm = 0;
};

struct ScanMeshStats {
  int isosurface_vertices = 0, components_dropped = 0, coarsening_passes = 0;
  // Pairs of triangles that crossed after the first coarsening pass, made without crossing
  // checks (0: it was kept as it was), and whether untangling left some, so that the pass was
  // made again with the checks.
  int first_pass_crossings = 0;
  bool first_pass_checked = false;
  int first_pass_crossings_left = 0;  // after the untangling, or the pass made again
  TopologyControlStats topology;
  double topology_seconds = 0, isosurface_seconds = 0, coarsening_seconds = 0;
};

// Throws InvalidInput if nothing in `field` lies inside, or nothing is left after the opening.
Mesh mesh_from_threshold(const Volume& field, const ScanMeshParams& params,
                         ScanMeshStats* stats = nullptr);

// The 0/1 indicator of `label` in a label map (voxels within 0.5 of it), in its geometry.
Volume label_indicator(const Volume& labels, double label);

}  // namespace refine
