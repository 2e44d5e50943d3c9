#pragma once
// The exact Euclidean distance transform of an inside-mask in world millimetres, by
// Felzenszwalb and Huttenlocher's lower envelope of parabolas, one grid axis after the other
// (the squared distance separates over axes, so anisotropic spacing is exact): O(N) per axis.
#include <vector>

#include "refine/mask/inside_mask.h"

namespace refine {

// For every voxel the squared distance (mm^2) to the nearest voxel centre whose inside flag is
// `to_inside` (0 at those voxels; kFarSquaredMm where the grid has none). Only voxels of
// the grid count: beyond the border is neither side. Lines are independent, so the result is
// the same for any thread count.
std::vector<float> squared_distance_mm(const InsideMask& mask, bool to_inside, int threads);

constexpr float kFarSquaredMm = 1e30f;

}  // namespace refine
