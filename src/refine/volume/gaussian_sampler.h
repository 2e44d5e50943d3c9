#pragma once
// Gaussian scale space evaluated exactly where it is needed: the value, gradient and Hessian
// of (G_sigma * I) at any world point, by direct separable convolution of the voxels with the
// sampled Gaussian and its derivatives. No derivative volume is ever stored, so the cost
// follows the mesh rather than the volume, and off-grid evaluation avoids the interpolation
// kinks that trilinear sampling of derivative images puts at voxel faces
// (EDGE-LOCALISATION.md: 0.16 voxel mean error for trilinear, 0.0002 for exact evaluation).
#include "refine/core/vec3.h"
#include "refine/volume/volume.h"

namespace refine {

struct ScaleSpaceJet {
  double value = 0;
  Vec3 gradient;        // world frame, intensity per mm
  Mat3 hessian{};       // world frame, intensity per mm^2 (only when order 2 was asked)
  bool inside = false;  // the point lies within the volume's sampled grid
};

class GaussianSampler {
 public:
  // Kernels are truncated at `truncation` standard deviations (4: at most 0.002 voxel error).
  explicit GaussianSampler(const Volume& volume, double truncation = 4.0);

  // order 0: value; 1: + gradient; 2: + Hessian. sigma_mm is isotropic in world space; on
  // anisotropic grids it becomes sigma_mm / spacing voxels along each axis. Outside the grid
  // the volume is extended by its border voxels, and `inside` is false. `truncation` > 0
  // overrides the constructor's for this call (coarse searches that need no 1e-3 accuracy).
  ScaleSpaceJet sample(const Vec3& world, double sigma_mm, int order, double truncation = 0) const;

  const Volume& volume() const { return volume_; }

 private:
  const Volume& volume_;
  double truncation_;
};

}  // namespace refine
