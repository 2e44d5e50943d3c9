#pragma once
// Finds the far side of a thin wall behind a vertex's edge and samples the profile the wall
// fit (wall_fit.h) needs (BLUR-AND-WALLS.md section 3, "Detect" and "Sample").
#include <functional>
#include <memory>

#include "refine/ops/wall_fit.h"
#include "refine/volume/gaussian_sampler.h"

namespace refine {

class ThinWallProbe {
 public:
  // `noise_sd`: of the volume's voxels (noise_estimate.h). `voxel_mm`: the detector's voxel
  // length (its largest spacing).
  ThinWallProbe(const GaussianSampler& sampler, double voxel_mm, double noise_sd);

  // `edge`: where ED put a vertex, within a voxel or so of its own edge (the edge rises towards
  // the bright side there).
  // `blur_variance(w)`: the PSF and voxel box variance along unit w (mm^2). The profile, or
  // nothing where no second edge of the opposite sign lies close behind.
  std::shared_ptr<const WallProfile> probe(
      const Vec3& edge, const std::function<double(const Vec3&)>& blur_variance) const;

  double noise_sd() const { return noise_sd_; }

 private:
  const GaussianSampler& sampler_;
  double voxel_mm_;
  double noise_sd_;
  double pre_blur_mm_;
  double derivative_noise_sd_;  // of the sigma-1 directional derivative, per mm
  double sample_noise_sd_;      // of one pre-blurred sample
};

}  // namespace refine
