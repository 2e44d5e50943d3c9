#pragma once
// The scanner's blur read from the image itself (`--psf auto`; BLUR-AND-WALLS.md section 1).
// At a blurred step edge the gradient magnitude at detection scale s is
// C / sqrt(2 pi (s^2 + b^2)), b^2 = PSF^2 + the voxel box along the normal, so 1/g^2 is linear
// in s^2 and two scales give b^2 at every edge point. Each point is located once at the coarse
// scale along a fixed direction, the fine scale is sampled where its own maximum lies (the
// blurred-ball shift), the curved edge's lower amplitude and a smooth multiplicative bias are
// divided out, and the points are pooled robustly: by the median on isotropic grids, by a
// Huber regression b_n^2 = sum_i n_i^2 beta_i over the grid axes on anisotropic ones (in-plane
// and through-plane blur differ). The pooled blur feeds the shift and the amplitude factor,
// three times.
#include <string>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/volume/gaussian_sampler.h"

namespace refine {

struct BlurEstimate {
  Vec3 psf_sigma_mm{0, 0, 0};        // per grid axis; 0 where no estimate could be trusted
  Vec3 standard_error_mm2{0, 0, 0};  // of the total blur variance beta_i per grid axis
  int candidates = 0;                // edge points offered
  int used = 0;                      // edge points that passed every guard
  // Empty when every axis was estimated; else why an axis fell back to no PSF.
  std::string warning;
  // Where too few isolated edges qualified: the blur read from thin walls instead (one sigma
  // for all axes, the profiles used), see estimate_blur_from_walls in wall_fit.h.
  bool from_walls = false;
  int wall_profiles = 0;
};

class BlurEstimator {
 public:
  // `fine_scale_mm`: the detector's final scale; the coarse scale is twice it.
  BlurEstimator(const GaussianSampler& sampler, double fine_scale_mm, int threads);

  // `edge_points`: positions on the object's edges (ED's results with no PSF assumed).
  BlurEstimate estimate(const std::vector<Vec3>& edge_points) const;

  // The fewest points, and the largest standard error of b^2 in units of the axis spacing
  // squared, for an estimate to be used (the study's limits).
  static constexpr int kMinPoints = 50;
  static constexpr double kMaxStandardError = 0.05;
  // ... unless the PSF^2 is at least this many standard errors and at least this fraction of
  // the candidate points were used.
  static constexpr double kClearOfZero = 4.0;
  static constexpr double kRepresentativeFraction = 0.5;

 private:
  struct EdgeSample;
  bool measure(const Vec3& p, EdgeSample& out) const;
  double total_blur(const EdgeSample& e, const Vec3& beta) const;
  double box_along(const EdgeSample& e) const;

  const GaussianSampler& sampler_;
  const Volume& volume_;
  double fine_scale_;
  double voxel_length_;
  int threads_;
};

}  // namespace refine
