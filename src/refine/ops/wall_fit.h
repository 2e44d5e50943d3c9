#pragma once
// Thin walls (BLUR-AND-WALLS.md section 3): the gradient maxima of two close edges of opposite
// sign push each other apart at every scale, so where ED finds such a pair both edges are fitted
// together with a curved blurred-slab model instead.
//
// Along a line through the vertex, t in mm along the direction in which its own edge falls
// (from the bright wall towards the dark side), the wall lies between e1 (the far edge) and e2
// (the vertex's own edge):
//   I(t) = A + (C - A) Phi(z1) + (B - C) Phi(z2),   z_i = (t - e_i) / s + s H_i
// A the level beyond the far edge, B beyond the own edge, C the wall's own density, s the total
// blur (PSF, voxel box and the profile's pre-blur), H2 the mean curvature of the own edge
// (positive when its centre of curvature lies behind it, at smaller t) and
// H1 = H2 / (1 - (e2 - e1) H2) the far edge's. A, B, e1 and e2 are free; s and C are fixed (C
// from one estimate per ED step over all thin-wall vertices: freed together with the edges it
// makes walls under about 3 voxels ill-posed).
#include <memory>
#include <optional>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

// What ED records where a second edge of the opposite sign lies close behind a vertex's edge.
struct WallProfile {
  Vec3 origin;                  // where ED put the vertex; sample k lies at origin + normal * t[k]
  Vec3 normal;                  // unit: the direction in which the own edge falls
  double blur_mm = 0;           // s
  double curvature_per_mm = 0;  // H2
  // Starting guesses: the two sigma-1 derivative maxima, each corrected for its curvature
  // dislocation. The maxima are pushed apart, so the edges lie between them.
  double far_start_mm = 0, own_start_mm = 0;
  double noise_sd = 0;           // of one sample
  double voxel_mm = 1;           // the detector's voxel length
  std::vector<double> t, value;  // the profile, pre-blurred, every half voxel
};

struct SlabModel {
  double a = 0, b = 0, e1 = 0, e2 = 0;  // A, B and the edges (mm along the profile)
};

// The model's value at t for wall density c, blur s and own-edge curvature h2.
double slab_value(const SlabModel& m, double c, double s, double h2, double t);

struct WallFit {
  SlabModel model;
  double rms = 0;  // residual root mean square
  int iterations = 0;
  bool converged = false;
  bool accepted = false;  // converged and passed the guards (see wall_fit.cpp)
  double thickness_mm() const { return model.e2 - model.e1; }
};

// Levenberg-Marquardt fit of A, B, e1, e2 with C and s fixed, started from the profile's
// guesses, and the guards.
WallFit fit_wall(const WallProfile& p, double wall_density);

// The wall's density for a run: the C that minimises the summed squared residuals of all the
// thin-wall fits together (each vertex keeps its own A, B, e1, e2), over an evenly strided
// subset of at most `max_profiles`. Nothing when there are too few profiles to tell.
struct WallDensityEstimate {
  double density = 0;
  int profiles_used = 0;
  double residual = 0;  // the summed (capped) squared residuals at that density
};
std::optional<WallDensityEstimate> estimate_wall_density(
    const std::vector<std::shared_ptr<const WallProfile>>& profiles, int threads,
    std::size_t max_profiles = 2000);

// The scanner's blur read from thin walls (--psf auto where no isolated edge could give it):
// the PSF sigma (mm) whose fits, each at the density best for that blur, leave the smallest
// summed residual over an evenly strided subset of at most `max_profiles` profiles measured
// with no PSF (their blur_mm then holds only the voxel box and the pre-blur). Searched from 0
// to `max_psf_mm`; nothing when too few profiles or the minimum lies at the end of the range.
struct WallBlurEstimate {
  double psf_sigma_mm = 0;
  double density = 0;
  int profiles_used = 0;
};
std::optional<WallBlurEstimate> estimate_blur_from_walls(
    const std::vector<std::shared_ptr<const WallProfile>>& profiles, double max_psf_mm, int threads,
    std::size_t max_profiles = 1000);

// The run-wide step: the wall density from all profiles (or `known`, a density estimated
// before in the run), then every profile's fit. Per vertex the position of its own fitted
// edge and the wall's thickness, or nothing where the fit was refused (ED then keeps its
// gradient maximum). Logs the density.
struct WallPlacement {
  Vec3 position;
  double thickness_mm = 0;
};
struct WallPlacements {
  std::vector<std::optional<WallPlacement>> at;  // per vertex
  int candidates = 0;
  std::optional<WallDensityEstimate> density;
};
WallPlacements place_on_walls(const std::vector<std::shared_ptr<const WallProfile>>& profiles,
                              int threads,
                              const std::optional<WallDensityEstimate>& known = std::nullopt);

}  // namespace refine
