#pragma once
// The standard deviation of a volume's voxel noise, for the thin-wall detection and its
// residual guard: 1.4826 times the median absolute second difference along the first grid
// axis (scaled by 1/sqrt(6), so that white noise of SD n gives n), over an evenly strided
// subset of voxels. Edges occupy few voxels and do not move a median; smooth intensity
// changes leave a second difference near zero. Correlated noise (reconstruction kernels)
// reads lower than its marginal SD.
#include "refine/volume/volume.h"

namespace refine {

double estimate_noise_sd(const Volume& volume, std::size_t max_samples = 1 << 20);

}  // namespace refine
