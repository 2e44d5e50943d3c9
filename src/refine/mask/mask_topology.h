#pragma once
// The topology of the iso-surface that marching tetrahedra would make of an inside-mask,
// read from the mask itself (no surface is built): the surface bounds a thickening of the
// simplicial complex K that the Kuhn split spans on the inside voxels, so its Euler
// characteristic is 2 chi(K), with chi(K) = vertices - edges + triangles - tetrahedra of K.
// Its components are the walls between an inside and an outside component: the components of
// both sides form a tree (each wall separates two, and space has no loops of walls), so there
// are (inside components + outside components - 1) of them. The genus summed over them is
// then walls - chi(K).
#include <cstdint>

#include "refine/mask/inside_mask.h"

namespace refine {

struct MaskTopology {
  int objects = 0;         // inside components
  int cavities = 0;        // outside components not reaching the border
  int surfaces = 0;        // components of the iso-surface: objects + cavities
  std::int64_t genus = 0;  // summed over the surfaces
  std::int64_t euler = 0;  // chi(K)
};

// Counts are summed per slice, so the result does not depend on the thread count.
MaskTopology mask_topology(const InsideMask& mask, int threads);

}  // namespace refine
