// --psf auto: the detector locates a subset of the vertices with no PSF assumed and reads the
// blur from those edges (blur_estimator.h), or from the thin walls where there are too few
// isolated edges (wall_fit.h).
#include <algorithm>
#include <cmath>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/wall_fit.h"

namespace refine {
namespace {

// At most this many vertices, evenly strided, are located to estimate the blur: the pooled
// estimate's standard error is then well under the study's 0.05 voxel^2 on noisy scans.
constexpr std::size_t kBlurSampleVertices = 4000;
// The blur searched for on thin walls: up to 2 voxel lengths, beyond any clinical scanner's.
constexpr double kMaxWallPsfVoxels = 2.0;

}  // namespace

const BlurEstimate& ScaleSpaceEdgeDetector::estimate_blur(const Mesh& mesh) {
  use_psf({});
  const std::size_t n = mesh.n_vertices();
  const std::size_t k = std::min(n, kBlurSampleVertices);
  std::vector<std::size_t> subset(k);
  for (std::size_t i = 0; i < k; ++i) subset[i] = i * n / k;
  const std::vector<Vec3> bright =
      params_.mode == EdgeMode::Accurate ? bright_sides(mesh) : std::vector<Vec3>(n);
  std::vector<EdgeLocation> found(k);
  std::vector<std::shared_ptr<const WallProfile>> walls(k);
  parallel_for(k, params_.threads, [&](std::size_t i) {
    const std::size_t v = subset[i];
    found[i] = locate(mesh.position(v), params_.max_distance_mm, bright[v], &walls[i]);
  });
  std::vector<Vec3> edges;
  for (const EdgeLocation& e : found)
    if (e.status == EdgeStatus::Found) edges.push_back(e.position);
  const BlurEstimator estimator(sampler_, final_sigma_, params_.threads);
  blur_estimate_ = estimator.estimate(edges);
  BlurEstimate& b = *blur_estimate_;
  // A scan of thin walls (cortical bone) has few isolated edges: read the blur from the walls.
  if (b.used < BlurEstimator::kMinPoints && params_.fit_thin_walls) {
    if (const auto w =
            estimate_blur_from_walls(walls, kMaxWallPsfVoxels * voxel_length_, params_.threads)) {
      b.psf_sigma_mm = {w->psf_sigma_mm, w->psf_sigma_mm, w->psf_sigma_mm};
      b.from_walls = true;
      // The walls give no standard error of their own (reported as null).
      b.standard_error_mm2 = Vec3{NAN, NAN, NAN};
      b.wall_profiles = w->profiles_used;
      b.warning.clear();
    }
  }
  use_psf(b.psf_sigma_mm);
  return b;
}

}  // namespace refine
