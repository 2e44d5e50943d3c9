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
};

struct ScanMeshStats {
  int isosurface_vertices = 0, components_dropped = 0, coarsening_passes = 0;
  TopologyControlStats topology;
  double topology_seconds = 0, isosurface_seconds = 0, coarsening_seconds = 0;
};

// Throws InvalidInput if nothing in `field` lies inside, or nothing is left after the opening.
Mesh mesh_from_threshold(const Volume& field, const ScanMeshParams& params,
                         ScanMeshStats* stats = nullptr);

// The 0/1 indicator of `label` in a label map (voxels within 0.5 of it), in its geometry.
Volume label_indicator(const Volume& labels, double label);

}  // namespace refine
