// The detector's corrections of a gradient maximum (METHOD.md section 1, BLUR-AND-WALLS.md
// section 2): the curvature shift with the blur's tangential part, the skew of an anisotropic
// blur, a smooth multiplicative bias, and the crowding test that tells a thin wall.
#include <algorithm>
#include <cmath>
#include <utility>

#include "refine/ops/curved_edge_profile.h"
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

// The curvature is read at twice the detection scale, where noise disturbs it far less (the
// Hessian's noise falls as scale^-3.5)...
constexpr double kCurvatureScale = 2.0;
// ...except where the detection scale itself reads a first-order shift that differs from it
// by more than kCurvatureSignificance times that reading's noise: on tips and ridges (a surface
// whose curvature changes within the kernel) the blurred isophote is blunter than the edge and
// the shift came out short (an ellipsoid's 4.8 mm tips on a 2 mm grid: -0.12 mm). On balls the
// isophotes are concentric at every scale, so the two readings agree; on a noisy scan only a
// difference the noise explains in under 5 % of edges switches. A false switch costs only the
// finer reading's noise; a missed one the tip's whole shortfall (the ellipsoid with PSF 1.2 mm
// and noise 5: mean |d| 0.061 mm at 5 times the noise, 0.057 at 3, 0.055 at 2; no other
// phantom of refine-accuracy changed by more than 0.0001).
constexpr double kCurvatureSignificance = 2.0;
// The coarse gradient of an edge with a neighbour within a few sigma falls below this part of
// what an isolated edge keeps.
constexpr double kIsolatedGradientFraction = 0.8;
// Only where the coarse kernel spans a sizeable arc (2 sigma times the largest principal
// curvature): below it the two readings differ by sampling rather than by the shape (a clean
// sphere of radius 6 final sigmas on a 2.5 mm axis read at one voxel came out 0.0086 ->
// 0.0116 mm with a gate of 0.25), and a clean scan (noise 0) would switch on any difference.
constexpr double kMinCurvatureScaleTimesCurvature = 0.35;

// The detector models the shape itself (edge_detector_shape.cpp) where the isophote is not a
// ball's: its principal curvatures differ by this many times their reading's noise and by
// this part of a voxel length in shift, where the reading's blur spans a sizeable arc (its
// sigma times the larger curvature: below that the remainder is under 1e-4 voxel, and a large
// organ would be modelled for nothing, the 512^3 bench's ED taking 2.6 times as long), or
// where blur times mean curvature exceeds the last limit (small balls). Three times the noise,
// not two: at two, one vertex in twenty of a noisy sphere passed by chance and took the model's
// own noise (the biased sphere 0.0198 -> 0.0201 voxel; back to 0.0198 at three, the ellipsoids
// and tori as they were).
constexpr double kShapeModelSignificance = 3.0;
constexpr double kShapeModelMinSpreadVoxels = 0.002;
constexpr double kShapeModelReadingArc = 0.1;
constexpr double kShapeModelBlurCurvature = 0.45;

struct Isophote {
  double gradient = 0;  // |grad L|
  Vec3 normal;          // grad L / |grad L|
  // K = P Hess P / |grad L| in the tangent plane (P = I - n n^T), signed so that the
  // gradient maximum lies at -1/2 tr(K Sigma) along the normal.
  Mat3 curvature{};
  double curvature_max = 0;  // the larger principal curvature's magnitude
};

Mat3 product(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k)
      for (int col = 0; col < 3; ++col) c[r][col] += a[r][k] * b[k][col];
  return c;
}

// I - w w^T: onto the plane normal to the unit vector w.
Mat3 tangent_projector(const Vec3& w) {
  Mat3 p = identity3();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) p[a][b] -= w[a] * w[b];
  return p;
}

// The two eigenvalues of a matrix that maps into a tangent plane and has the normal as its
// third, zero, eigenvector (real for the products here of a symmetric and a symmetric
// positive semidefinite matrix): e1 + e2 = tr M and e1^2 + e2^2 = tr M^2. Larger first.
std::pair<double, double> tangent_plane_eigenvalues(const Mat3& m) {
  double trace = 0, trace_sq = 0;
  for (int a = 0; a < 3; ++a) {
    trace += m[a][a];
    for (int b = 0; b < 3; ++b) trace_sq += m[a][b] * m[b][a];
  }
  const double half = 0.5 * trace;
  const double spread = std::sqrt(std::max(0.0, 0.5 * trace_sq - half * half));
  return {half + spread, half - spread};
}

Isophote isophote_at(const ScaleSpaceJet& j) {
  Isophote iso;
  iso.gradient = norm(j.gradient);
  if (!(iso.gradient > 0)) return iso;
  const Vec3 w = j.gradient / iso.gradient;
  iso.normal = w;
  const Mat3 proj = tangent_projector(w);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d)
          iso.curvature[a][d] += proj[a][b] * j.hessian[b][c] * proj[c][d] / iso.gradient;
  const auto [k1, k2] = tangent_plane_eigenvalues(iso.curvature);
  iso.curvature_max = std::max(std::abs(k1), std::abs(k2));
  return iso;
}

struct FirstOrderShift {
  Vec3 shift;
  double h = 0, s_times_h = 0;
  bool ok = false;
};

// From the gradient maximum to the edge: the curvature shift with the blur's tangential part,
// the exact ball's higher-order part and the skew of an anisotropic blur.
FirstOrderShift first_order_shift(const Isophote& iso, const Mat3& blur) {
  FirstOrderShift out;
  const Vec3 w = iso.normal;
  const Mat3& curvature = iso.curvature;
  const double s2_normal = quadratic_form(blur, w, w);
  double trace_k = 0, trace_k_blur = 0, trace_tangential_blur = 0;
  for (int a = 0; a < 3; ++a) {
    trace_k += curvature[a][a];
    trace_tangential_blur += blur[a][a];
    for (int b = 0; b < 3; ++b) trace_k_blur += curvature[a][b] * blur[b][a];
  }
  trace_tangential_blur -= s2_normal;
  const double h = 0.5 * trace_k;  // mean isophote curvature
  const double s2_tangential = 0.5 * trace_tangential_blur;
  out.h = h;
  out.ok = std::isfinite(h) && std::isfinite(trace_k_blur);
  out.s_times_h = out.ok ? std::sqrt(s2_tangential) * std::abs(h) : 0;
  if (!out.ok) return out;
  // To first order 1/2 tr(K Sigma); the exact ball's higher-order part with the mean
  // tangential blur. With isotropic blur both are the blurred-ball shift exactly.
  const double ball = blurred_ball_shift(s2_tangential, h);
  // Blur correlated between the normal and a tangent (an oblique normal on an anisotropic
  // grid) skews the profile: its mode, the gradient maximum, moves back by
  // 3/2 c^T K c / (n^T Sigma n), c = P Sigma n (from the skew of the curved, blurred step).
  const Vec3 sw = mul(blur, w);
  const Vec3 c = sw - w * s2_normal;
  const double skew = 1.5 * quadratic_form(curvature, c, c) / s2_normal;
  out.shift = w * (0.5 * trace_k_blur - skew - (s2_tangential * h - ball));
  return out;
}

}  // namespace

Vec3 first_order_curvature_shift(const ScaleSpaceJet& reading, const Mat3& blur) {
  const Isophote iso = isophote_at(reading);
  if (!(iso.gradient > 0)) return {};
  return first_order_shift(iso, blur).shift;
}

void ScaleSpaceEdgeDetector::use_psf(const Vec3& sigma_mm) {
  psf_sigma_mm_ = sigma_mm;
  intrinsic_blur_ = intrinsic_blur_covariance(volume_, sigma_mm);
  final_sigma_ = grid_final_sigma_;
  // A scan blurred beyond the grid's final scale holds no finer detail: detecting below its
  // blur resolves nothing more and only lets in noise (a straight edge's localisation noise
  // falls as s^-3.5 (s^2 + PSF^2)^1.5 with the final scale s, for every s; curvature and
  // neighbouring edges set the upper limit). Stopping at the PSF's smallest sigma is the
  // heuristic between the two (sphere R 14, PSF 2, noise 5: mean |d| 0.064 -> 0.028 voxel),
  // no wider than the region of capture, nor than the kernels' reach on the finest axis.
  if (params_.mode == EdgeMode::Accurate && params_.final_sigma_voxels == 0) {
    const double blur = std::min({sigma_mm.x, sigma_mm.y, sigma_mm.z});
    const double widest =
        std::min(params_.max_distance_mm, kMaxKernelRadius * volume_.min_spacing() / 8);
    final_sigma_ = std::max(final_sigma_, std::min(blur, widest));
  }
}

double ScaleSpaceEdgeDetector::psf_variance_along(const Vec3& w) const {
  const Vec3 n = mul_transposed(volume_.direction(), w);
  const Vec3& s = psf_sigma_mm_;
  return n.x * n.x * s.x * s.x + n.y * n.y * s.y * s.y + n.z * n.z * s.z * s.z;
}

double ScaleSpaceEdgeDetector::hessian_noise_sd(double sigma_mm) const {
  // White voxel noise n through the sampled Gaussian's second derivative along one axis and
  // its smoothing along the other two: n sqrt(3 / (32 pi^1.5)) s^-3.5 in voxels of the mean
  // spacing h (s = sigma / h), per mm^2 after dividing by h^2.
  const Vec3& h = volume_.spacing();
  const double mean_spacing = std::cbrt(h.x * h.y * h.z);
  const double s = sigma_mm / mean_spacing;
  return walls_.noise_sd() * std::sqrt(3.0 / (32.0 * std::pow(M_PI, 1.5))) * std::pow(s, -3.5) /
         (mean_spacing * mean_spacing);
}

ScaleSpaceEdgeDetector::Dislocation ScaleSpaceEdgeDetector::dislocation_correction(
    const Vec3& p, double sigma) const {
  Dislocation out;
  // The whole blur: detection scale, PSF and voxel box. Along the normal it sets the bias
  // shift; its tangential part sets the curvature shift (BLUR-AND-WALLS.md section 2).
  Mat3 blur = intrinsic_blur_;
  for (int a = 0; a < 3; ++a) blur[a][a] += sigma * sigma;
  Isophote iso = isophote_at(sampler_.sample(p, kCurvatureScale * sigma, 2));
  double iso_sigma = kCurvatureScale * sigma;
  double fine_gradient = -1;  // |grad L| at p and sigma, once sampled
  if (std::isfinite(iso.curvature_max) &&
      kCurvatureScale * sigma * iso.curvature_max > kMinCurvatureScaleTimesCurvature) {
    const Isophote fine = isophote_at(sampler_.sample(p, sigma, 2));
    fine_gradient = fine.gradient;
    double difference = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        difference += (fine.curvature[a][b] - iso.curvature[a][b]) * blur[b][a];
    const double tangential = 0.5 * (blur[0][0] + blur[1][1] + blur[2][2] -
                                     quadratic_form(blur, fine.normal, fine.normal));
    // The shift's noise: 1/2 b^2 (L_uu + L_vv) / g, and for white noise Cov(L_uu, L_vv) is a
    // third of Var(L_uu), so sd(L_uu + L_vv) = sqrt(8/3) hessian_noise_sd.
    const double noise =
        tangential * std::sqrt(2.0 / 3.0) * hessian_noise_sd(sigma) / fine.gradient;
    // An isolated edge keeps sqrt((s^2 + b^2) / (4 s^2 + b^2)) >= 1/2 of its fine gradient at
    // twice the scale; much less means another edge close by (a thin wall) took it, and its
    // curvature reading is the pair's, not this edge's: the coarse one stays.
    const double b2 = quadratic_form(intrinsic_blur_, fine.normal, fine.normal);
    const double isolated_ratio = std::sqrt((sigma * sigma + b2) / (4 * sigma * sigma + b2));
    const bool isolated =
        iso.gradient >= kIsolatedGradientFraction * isolated_ratio * fine.gradient;
    if (fine.gradient > flat_threshold_ && isolated &&
        0.5 * std::abs(difference) > kCurvatureSignificance * noise)
      iso = fine, iso_sigma = sigma;
  }
  const double g = iso.gradient;
  if (!(g > flat_threshold_)) return out;
  out.parts.curvature_sigma = iso_sigma;
  const Vec3 w = iso.normal;
  const Mat3& curvature = iso.curvature;
  const double s2_normal = quadratic_form(blur, w, w);
  const FirstOrderShift f = first_order_shift(iso, blur);
  const double h = f.h;
  const bool curvature_ok = f.ok;
  out.s_times_h = f.s_times_h;
  Vec3& shift = out.shift;
  if (params_.correct_curvature && curvature_ok) {
    out.parts.curvature_shift = f.shift;
    shift += f.shift;
    // Beyond a ball: principal curvatures that differ by more than the reading's noise
    // explains, or a ball small against the blur.
    const auto [k1, k2] = tangent_plane_eigenvalues(curvature);
    const double s2_tangential = 0.5 * (blur[0][0] + blur[1][1] + blur[2][2] - s2_normal);
    const double spread = 0.5 * s2_tangential * std::abs(k1 - k2);
    const double noise =
        s2_tangential * std::sqrt(2.0 / 3.0) * hessian_noise_sd(iso_sigma) / iso.gradient;
    const double reading_arc =
        std::sqrt(quadratic_form(intrinsic_blur_, w, w) + iso_sigma * iso_sigma) *
        std::max(std::abs(k1), std::abs(k2));
    out.parts.beyond_ball = f.s_times_h > kShapeModelBlurCurvature ||
                            (spread > kShapeModelSignificance * noise &&
                             spread > kShapeModelMinSpreadVoxels * voxel_length_ &&
                             reading_arc > kShapeModelReadingArc);
  }
  const double psf2 = psf_variance_along(w);
  // Probes either side of the edge tell whether another edge is near (a thin wall, a
  // neighbour) and, if not, estimate a smooth multiplicative bias field b, which moves the
  // gradient maximum by s^2 d(ln b)/dw. On the plateaus the image is c*b, so the difference of
  // the directional derivatives over the difference of the values estimates d(ln b)/dw; the
  // edge's own tails cancel by symmetry where it is flat, and where it is curved their skew is
  // taken out first.
  const double k = kPlateauProbeSigmas * std::sqrt(sigma * sigma + psf2);
  if (curvature_ok && k * std::abs(h) < kProbeCurvatureLimit) {
    const double g_edge =
        fine_gradient >= 0 ? fine_gradient : norm(sampler_.sample(p, sigma, 1).gradient);
    const ScaleSpaceJet plus = sampler_.sample(p + w * k, sigma, 1);
    const ScaleSpaceJet minus = sampler_.sample(p - w * k, sigma, 1);
    const double slope =
        std::max(std::abs(dot(plus.gradient, w)), std::abs(dot(minus.gradient, w)));
    out.crowded = slope >= kCrowdedSlopeFraction * g_edge;
    const double dv = plus.value - minus.value;
    if (params_.correct_bias && plus.inside && minus.inside &&
        slope < kBiasProbeSlopeFraction * g_edge && std::abs(dv) > 0) {
      // A curved edge's own tails differ either side of its maximum (curved_edge_profile.h),
      // by the principal curvatures times the tangential blur along them: the eigenvalues of
      // -K P Sigma P, positive where the surface bends towards the bright side. Taken out, so
      // that a clean ball reads no field.
      const Mat3 proj = tangent_projector(w);
      const auto [e1, e2] =
          tangent_plane_eigenvalues(product(curvature, product(proj, product(blur, proj))));
      const double tails = std::exp(0.5 * curved_edge_tail_asymmetry(s2_normal, -e2, -e1, k));
      const double dlnb = (dot(plus.gradient, w) / tails - dot(minus.gradient, w) * tails) / dv;
      if (std::abs(dlnb) < kMaxBiasLogGradientPerVoxel / voxel_length_) {
        shift -= w * (s2_normal * dlnb);
        out.parts.bias_log_slope = dlnb;
      }
    }
  } else if (curvature_ok && params_.correct_bias) {
    // Too curved for the probes (an ellipsoid's tips: -0.09 mm under a 15 % field): the field
    // is smooth, and the neighbours' readings give it here (edge_detector_bias.cpp).
    out.parts.borrows_bias = true;
  }
  out.parts.normal_variance = s2_normal;
  return out;
}

}  // namespace refine
