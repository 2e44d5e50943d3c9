#include "refine/mask/topology_control.h"

#include "refine/mask/mask_components.h"
#include "refine/mask/morphology.h"

namespace refine {

TopologyControlStats control_topology(InsideMask& mask, const TopologyControlParams& params) {
  TopologyControlStats s;
  s.before = mask_topology(mask, params.threads);
  s.closed_voxels = close_mask(mask, params.close_mm, params.threads);
  s.opened_voxels = open_mask(mask, params.open_mm, params.threads);
  if (params.fill_cavities) s.filled = fill_cavities(mask);
  s.after = mask_topology(mask, params.threads);
  return s;
}

}  // namespace refine
