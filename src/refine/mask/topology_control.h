#pragma once
// Topology control of an inside-mask before its iso-surface is made (issue 11): a threshold
// of real anatomy has handles and tunnels of a voxel's width (vessels, gaps between gyri, thin
// bone) and enclosed cavities, which the remeshing protocol would carry through to the
// output, since it never changes topology.
#include <cstddef>

#include "refine/mask/inside_mask.h"
#include "refine/mask/mask_components.h"
#include "refine/mask/mask_topology.h"

namespace refine {

struct TopologyControlParams {
  bool fill_cavities = true;
  double close_mm = 0;  // closing radius (0: none)
  double open_mm = 0;   // opening radius (0: none)
  int threads = 0;
};

struct TopologyControlStats {
  MaskTopology before, after;
  std::size_t closed_voxels = 0, opened_voxels = 0;  // voxels the closing / opening changed
  CavityCount filled;
};

// Closing, then opening, then cavity filling (last, so that neither leaves a cavity behind;
// a closing can enclose a pocket).
TopologyControlStats control_topology(InsideMask& mask, const TopologyControlParams& params);

}  // namespace refine
