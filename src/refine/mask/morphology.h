#pragma once
// Morphological closing and opening of an inside-mask with a ball of a radius in world mm
// (on anisotropic spacing r / spacing_i voxels along axis i), by thresholding exact Euclidean
// distance transforms: dilation keeps the voxels within r of the inside, erosion those farther
// than r from the outside. Closing fills gaps, holes and tunnels narrower than 2r (so it
// removes handles of the outside, such as the gaps between gyri or a thin foramen); opening
// cuts bridges and handles of the inside thinner than 2r. Beyond the grid is neither side
// (the scan is taken to continue there), so closing never loses and opening never gains a
// voxel, also at the border.
#include <cstddef>

#include "refine/mask/inside_mask.h"

namespace refine {

// Both return how many voxels changed. r_mm <= 0 leaves the mask alone.
std::size_t close_mask(InsideMask& mask, double r_mm, int threads);
std::size_t open_mask(InsideMask& mask, double r_mm, int threads);

}  // namespace refine
