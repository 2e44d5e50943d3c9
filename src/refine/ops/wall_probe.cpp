#include "refine/ops/wall_probe.h"

#include <cmath>
#include <vector>

namespace refine {
namespace {

// The profile is sampled from the volume blurred by 0.7 voxel: the sampled Gaussian of that
// width interpolates between voxels with aliasing below 1e-4 of the signal, unlike trilinear
// interpolation, which biases the thickness by -0.03..-0.07 voxel unless modelled per sample.
constexpr double kPreBlurVoxels = 0.7;
constexpr double kStepVoxels = 0.5;  // of the profile, and of the peaks' refinement
// The scan only chooses a window and starting guesses: 3 sigma kernels (a third cheaper).
constexpr double kScanTruncation = 3.0;
// Detection (BLUR-AND-WALLS.md): a sigma-1 derivative peak of the opposite sign within
// 3.5 sqrt(1.5^2 + b^2) voxels behind the edge, at least 15 % of the edge's own strength and
// 6 noise SD. It flags walls of 1-6 voxels, and neither solid balls nor 8-voxel walls.
constexpr double kReach = 3.5;
constexpr double kMinRelativeStrength = 0.15;
constexpr double kMinNoiseMultiple = 6;
constexpr double kCurvatureScaleVoxels = 1.5;
// The own maximum is sought this many voxels either side of the position ED found.
constexpr int kOwnVoxels = 2;

// Parabola through three equally spaced samples: the vertex's offset in steps, within +-0.5.
double parabola_offset(double before, double at, double after) {
  const double curvature = before - 2 * at + after;
  if (!(std::abs(curvature) > 0)) return 0;
  return std::clamp(0.5 * (before - after) / curvature, -0.5, 0.5);
}

}  // namespace

ThinWallProbe::ThinWallProbe(const GaussianSampler& sampler, double voxel_mm, double noise_sd)
    : sampler_(sampler),
      voxel_mm_(voxel_mm),
      noise_sd_(noise_sd),
      pre_blur_mm_(kPreBlurVoxels * voxel_mm) {
  // White noise of SD n through a Gaussian of sigma_i voxels along each axis: n^2 times
  // prod_i 1 / (2 sqrt(pi) sigma_i), and for the derivative along one axis at one voxel
  // 1 / (4 sqrt(pi)) in place of that axis's factor, per voxel^2 (isotropic voxels assumed
  // for the derivative: it only sets a detection threshold).
  const Vec3& sp = sampler.volume().spacing();
  double gain = 1;
  for (int a = 0; a < 3; ++a) gain /= 2 * std::sqrt(M_PI) * pre_blur_mm_ / sp[a];
  sample_noise_sd_ = noise_sd * std::sqrt(gain);
  derivative_noise_sd_ = noise_sd / (4 * std::pow(M_PI, 0.75)) / voxel_mm;
}

std::shared_ptr<const WallProfile> ThinWallProbe::probe(
    const Vec3& edge, const std::function<double(const Vec3&)>& blur_variance) const {
  const double h = voxel_mm_, step = kStepVoxels * h;
  const ScaleSpaceJet at_edge = sampler_.sample(edge, h, 1, kScanTruncation);
  const double g = norm(at_edge.gradient);
  if (!at_edge.inside || !(g > 0)) return nullptr;
  const Vec3 up = at_edge.gradient / g;  // towards the bright side
  auto derivative = [&](double t, double* out) {
    const ScaleSpaceJet j = sampler_.sample(edge + up * t, h, 1, kScanTruncation);
    *out = dot(j.gradient, up);
    return j.inside;
  };
  const double b2 = blur_variance(up);
  const int last = static_cast<int>(std::floor(kReach * std::sqrt(2.25 * h * h + b2) / h));
  // The scan: the sigma-1 derivative along `up` every voxel, from kOwnVoxels in front of the
  // edge to the reach behind it (every vertex pays for it, so it is coarse; the two peaks it
  // finds are refined on a half-voxel grid only where it finds a wall).
  std::vector<double> d(last + kOwnVoxels + 1);
  auto at = [&](int k) -> double& { return d[k + kOwnVoxels]; };
  at(0) = dot(at_edge.gradient, up);
  for (int k = -kOwnVoxels; k <= last; ++k)
    if (k != 0 && !derivative(k * h, &at(k))) return nullptr;
  int own = 0;
  for (int k = -kOwnVoxels + 1; k < kOwnVoxels; ++k)
    if (at(k) > at(own)) own = k;
  if (at(own - 1) > at(own) || at(own + 1) > at(own)) return nullptr;  // no own maximum near
  int far = own + 1;
  for (int k = own + 1; k <= last; ++k)
    if (at(k) < at(far)) far = k;
  const double own_strength = at(own);
  if (far >= last || !(at(far) < 0) || -at(far) < kMinRelativeStrength * own_strength ||
      -at(far) < kMinNoiseMultiple * derivative_noise_sd_)
    return nullptr;
  // Each peak on the half-voxel grid around it: the best of three, then a parabola.
  auto refine_peak = [&](int k, double sign, double* t_out) {
    double before = 0, after = 0;
    if (!derivative((k - 0.5) * h, &before) || !derivative((k + 0.5) * h, &after)) return false;
    double c = sign * at(k), b = sign * before, a = sign * after, t = k * h;
    if (b > c) {  // the peak lies in the lower half step
      const double bb = sign * at(k - 1);
      a = c, c = b, b = bb, t -= step;
    } else if (a > c) {
      const double aa = sign * at(k + 1);
      b = c, c = a, a = aa, t += step;
    }
    *t_out = t + parabola_offset(b, c, a) * step;
    return true;
  };
  double own_up = 0, far_up = 0;
  if (!refine_peak(own, 1, &own_up) || !refine_peak(far, -1, &far_up)) return nullptr;

  auto p = std::make_shared<WallProfile>();
  p->origin = edge;
  p->normal = up * -1.0;
  p->voxel_mm = h;
  p->noise_sd = sample_noise_sd_;
  p->blur_mm = std::sqrt(b2 + pre_blur_mm_ * pre_blur_mm_);
  // Mean isophote curvature at 1.5 voxels where the own edge's gradient peaks, signed positive
  // when the centre of curvature lies behind the edge (on the bright side). Not at ED's scale,
  // twice the final one: there a thin wall's two edges blur into one bump whose gradient
  // vanishes near the edges, and the curvature with it. Curvatures too strong for the model's
  // first-order curvature term are refused.
  const ScaleSpaceJet j2 = sampler_.sample(edge + up * own_up, kCurvatureScaleVoxels * h, 2);
  const double g2 = norm(j2.gradient);
  if (!(g2 > 0)) return nullptr;
  const Vec3 w = j2.gradient / g2;
  const double lap = j2.hessian[0][0] + j2.hessian[1][1] + j2.hessian[2][2];
  const double h2 = -(lap - dot(w, mul(j2.hessian, w))) / (2 * g2);
  const double s1_2 = h * h + b2;
  if (!(std::abs(h2) * std::sqrt(s1_2) < 0.5)) return nullptr;
  p->curvature_per_mm = h2;
  // A sigma-1 maximum lies s1^2 H towards its edge's centre of curvature (smaller t).
  p->own_start_mm = -own_up + s1_2 * h2;
  const double q = 1 - (p->own_start_mm + far_up) * h2;
  if (!(q > 0.5)) return nullptr;  // as thick as half its radius of curvature: a solid object
  p->far_start_mm = -far_up + s1_2 * h2 / q;
  const double margin = 3 * p->blur_mm + h;
  const double t0 = p->far_start_mm - margin, t1 = p->own_start_mm + margin;
  for (double t = t0; t <= t1 + 1e-9 * h; t += step) {
    const ScaleSpaceJet j = sampler_.sample(edge + p->normal * t, pre_blur_mm_, 0);
    if (!j.inside) return nullptr;
    p->t.push_back(t);
    p->value.push_back(j.value);
  }
  return p;
}

}  // namespace refine
