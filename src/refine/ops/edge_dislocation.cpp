// The detector's corrections of a gradient maximum (METHOD.md section 1, BLUR-AND-WALLS.md
// section 2): the curvature shift with the blur's tangential part, the skew of an anisotropic
// blur, a smooth multiplicative bias, and the crowding test that tells a thin wall.
#include <cmath>

#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// The probes that test for crowding and estimate the bias sit this many blur sigmas either
// side of the edge: on the plateaus of an isolated edge (its gradient there is 0.04 of the
// peak).
constexpr double kPlateauProbeSigmas = 2.5;
// ...and only where they stay on this patch of surface: probe distance times curvature below
// this (the surface bends away from the probe line by under a quarter of the distance).
constexpr double kProbeCurvatureLimit = 0.5;
// A smooth field slopes the plateaus by a few percent of the edge's own gradient; a probe that
// sees half of it has another edge close enough to push this maximum (by 0.1 voxel for a
// 4-voxel wall at sigma 1.5, 0.003 for 6): crowded.
constexpr double kCrowdedSlopeFraction = 0.5;
// A probe that sees a quarter of it is near another edge: no bias is estimated there.
constexpr double kBiasProbeSlopeFraction = 0.25;
// Beyond 10 % per voxel length a field is not smooth and its estimate is not trusted.
constexpr double kMaxBiasLogGradientPerVoxel = 0.1;

}  // namespace

void ScaleSpaceEdgeDetector::use_psf(const Vec3& sigma_mm) {
  psf_sigma_mm_ = sigma_mm;
  intrinsic_blur_ = intrinsic_blur_covariance(volume_, sigma_mm);
}

double ScaleSpaceEdgeDetector::psf_variance_along(const Vec3& w) const {
  const Vec3 n = mul_transposed(volume_.direction(), w);
  const Vec3& s = psf_sigma_mm_;
  return n.x * n.x * s.x * s.x + n.y * n.y * s.y * s.y + n.z * n.z * s.z * s.z;
}

ScaleSpaceEdgeDetector::Dislocation ScaleSpaceEdgeDetector::dislocation_correction(
    const Vec3& p, double sigma) const {
  Dislocation out;
  const ScaleSpaceJet j = sampler_.sample(p, 2 * sigma, 2);
  const double g = norm(j.gradient);
  if (!(g > flat_threshold_)) return out;
  const Vec3 w = j.gradient / g;
  // The whole blur: detection scale, PSF and voxel box. Along the normal it sets the bias
  // shift; its tangential part sets the curvature shift (BLUR-AND-WALLS.md section 2).
  Mat3 blur = intrinsic_blur_;
  for (int a = 0; a < 3; ++a) blur[a][a] += sigma * sigma;
  const double s2_normal = quadratic_form(blur, w, w);
  // The isophote's curvature tensor K = P Hess P / g in the tangent plane (P = I - w w^T),
  // signed so that the gradient maximum lies at -1/2 tr(K Sigma) along w.
  Mat3 proj = identity3();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) proj[a][b] -= w[a] * w[b];
  Mat3 curvature{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d)
          curvature[a][d] += proj[a][b] * j.hessian[b][c] * proj[c][d] / g;
  double trace_k = 0, trace_k_blur = 0, trace_tangential_blur = 0;
  for (int a = 0; a < 3; ++a) {
    trace_k += curvature[a][a];
    trace_tangential_blur += blur[a][a];
    for (int b = 0; b < 3; ++b) trace_k_blur += curvature[a][b] * blur[b][a];
  }
  trace_tangential_blur -= s2_normal;
  const double h = 0.5 * trace_k;  // mean isophote curvature
  const double s2_tangential = 0.5 * trace_tangential_blur;
  const bool curvature_ok = std::isfinite(h) && std::isfinite(trace_k_blur);
  out.s_times_h = curvature_ok ? std::sqrt(s2_tangential) * std::abs(h) : 0;
  Vec3& shift = out.shift;
  if (params_.correct_curvature && curvature_ok) {
    // To first order 1/2 tr(K Sigma); the exact ball's higher-order part with the mean
    // tangential blur. With isotropic blur both are the blurred-ball shift exactly.
    const double ball = blurred_ball_shift(s2_tangential, h);
    // Blur correlated between the normal and a tangent (an oblique normal on an anisotropic
    // grid) skews the profile: its mode, the gradient maximum, moves back by
    // 3/2 c^T K c / (n^T Sigma n), c = P Sigma n (from the skew of the curved, blurred step).
    const Vec3 sw = mul(blur, w);
    const Vec3 c = sw - w * s2_normal;
    const double skew = 1.5 * quadratic_form(curvature, c, c) / s2_normal;
    shift += w * (0.5 * trace_k_blur - skew - (s2_tangential * h - ball));
  }
  const double psf2 = psf_variance_along(w);
  // Probes either side of the edge tell whether another edge is near (a thin wall, a
  // neighbour) and, if not, estimate a smooth multiplicative bias field b, which moves the
  // gradient maximum by s^2 d(ln b)/dw. On the plateaus the image is c*b, so the difference of
  // the directional derivatives over the difference of the values estimates d(ln b)/dw; the
  // edge's own tails cancel by symmetry.
  const double k = kPlateauProbeSigmas * std::sqrt(sigma * sigma + psf2);
  if (curvature_ok && k * std::abs(h) < kProbeCurvatureLimit) {
    const double g_edge = norm(sampler_.sample(p, sigma, 1).gradient);
    const ScaleSpaceJet plus = sampler_.sample(p + w * k, sigma, 1);
    const ScaleSpaceJet minus = sampler_.sample(p - w * k, sigma, 1);
    const double slope =
        std::max(std::abs(dot(plus.gradient, w)), std::abs(dot(minus.gradient, w)));
    out.crowded = slope >= kCrowdedSlopeFraction * g_edge;
    const double dv = plus.value - minus.value;
    if (params_.correct_bias && plus.inside && minus.inside &&
        slope < kBiasProbeSlopeFraction * g_edge && std::abs(dv) > 0) {
      const double dlnb = (dot(plus.gradient, w) - dot(minus.gradient, w)) / dv;
      if (std::abs(dlnb) < kMaxBiasLogGradientPerVoxel / voxel_length_)
        shift -= w * (s2_normal * dlnb);
    }
  }
  return out;
}

}  // namespace refine
