#pragma once
// Connected components of an inside-mask in the Kuhn split's 14-neighbourhood (see
// inside_mask.h), and cavity filling.
#include <cstddef>

#include "refine/mask/inside_mask.h"

namespace refine {

// Components of the inside voxels (`inside` true) or of the outside voxels. Outside voxels
// on the grid's border all meet the outside beyond it, so they count as one component
// together with it; the outside has at least that one component, even with no voxel.
int count_components(const InsideMask& mask, bool inside);

struct CavityCount {
  int cavities = 0;        // outside components enclosed by the inside
  std::size_t voxels = 0;  // voxels they held, now inside
};

// Makes every outside voxel that is not connected to the grid's border inside: the walls of
// cavities (a ventricle, the marrow of a bone) are no longer surfaces of the mask.
CavityCount fill_cavities(InsideMask& mask);

}  // namespace refine
