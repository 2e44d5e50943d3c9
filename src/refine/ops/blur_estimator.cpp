#include "refine/ops/blur_estimator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "refine/core/parallel.h"
#include "refine/ops/point_spread.h"

namespace refine {
namespace {

// The curved-edge amplitude (curved_edge_amplitude) is fitted for total blur variance times the
// largest principal curvature squared up to 0.5; points are used up to this, and the scales are
// chosen so that the coarse one alone stays under kMaxScaleCurvature, leaving room for the blur.
constexpr double kMaxBlurCurvature = 0.45;
constexpr double kMaxScaleCurvature = 0.3;
// Probes this many coarse scales either side of the edge must see under a quarter of its
// gradient: a closer second edge (a thin wall) bends both profiles.
constexpr double kCrowdingProbe = 2.5;
constexpr double kCrowdingRatio = 0.25;
// The line between the probes is scanned at this many points a side for an edge of the
// opposite sign, one tenth of the edge's gradient or more (a wall of 1-6 voxels).
constexpr int kWallScanSteps = 6;
constexpr double kWallRatio = 0.1;
// A bias field sloping more than 10 % per voxel is not smooth; such points are dropped.
constexpr double kMaxBiasSlopePerVoxel = 0.1;
// The pooled blur feeds the shift and the amplitude factor; three rounds converge (study).
constexpr int kPoolingRounds = 3;
// 1.4826 MAD estimates a normal SD; the median's efficiency adds 1.25.
constexpr double kMadToSd = 1.4826;
constexpr double kMedianEfficiency = 1.25;
constexpr double kHuberTuning = 1.345;
// The estimator's own bias on clean balls is 0.01-0.02 voxel^2 of b^2: a PSF variance below
// 0.01 voxel^2 (sigma 0.1 voxel) cannot be told from none, and none is assumed.
constexpr double kResolvablePsf2 = 0.01;

// The gradient maximum of a blurred curved edge, relative to a flat one of the same blur S:
// 1 - S p/4 - S^2 (a p^2 + b q) - S^3 (c p^3 + d p q) - S^4 (e p^4 + f p^2 q),
// p = k1^2 + k2^2, q = k1^2 k2^2. The first order is the study's; the rest a least-squares fit
// to the exact blurred-ball and blurred-cylinder profiles for S k^2 up to 0.5 (largest misfit
// 0.0035, the ball's; 0.0004 the cylinder's).
double curved_edge_amplitude(double s, double p, double q) {
  constexpr double a = 0.1435, b = 0.4504, c = 1.5597, d = -5.2061, e = -1.9494, f = 6.5834;
  const double s2 = s * s;
  return 1 - s * p / 4 - s2 * (a * p * p + b * q) - s2 * s * (c * p * p * p + d * p * q) -
         s2 * s2 * (e * p * p * p * p + f * p * p * q);
}

double median(std::vector<double> x) {
  if (x.empty()) return 0;
  const auto mid = x.begin() + static_cast<std::ptrdiff_t>(x.size() / 2);
  std::nth_element(x.begin(), mid, x.end());
  double m = *mid;
  if (x.size() % 2 == 0) m = 0.5 * (m + *std::max_element(x.begin(), mid));
  return m;
}

double mad(const std::vector<double>& x, double centre) {
  std::vector<double> d(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) d[i] = std::abs(x[i] - centre);
  return median(d);
}

// Solves the symmetric system a x = b of size n <= 3 by Gaussian elimination; false when
// singular.
bool solve(std::array<std::array<double, 3>, 3> a, std::array<double, 3> b, int n,
           std::array<double, 3>& x) {
  for (int c = 0; c < n; ++c) {
    int pivot = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(a[r][c]) > std::abs(a[pivot][c])) pivot = r;
    if (!(std::abs(a[pivot][c]) > 1e-12)) return false;
    std::swap(a[c], a[pivot]);
    std::swap(b[c], b[pivot]);
    for (int r = c + 1; r < n; ++r) {
      const double f = a[r][c] / a[c][c];
      for (int k = c; k < n; ++k) a[r][k] -= f * a[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < n; ++k) s -= a[r][k] * x[k];
    x[r] = s / a[r][r];
  }
  return true;
}

}  // namespace

struct BlurEstimator::EdgeSample {
  Vec3 origin, w;               // the line p + t w, w the fine-scale gradient direction
  Vec3 normal_local;            // w in grid coordinates (its squares weight the axes' blur)
  double fine = 0, coarse = 0;  // the two scales (mm)
  double h = 0;                 // signed mean curvature (ED's convention)
  double curvature2 = 0;        // k1^2 + k2^2
  double curvature4 = 0;        // k1^2 k2^2
  double kappa_max = 0;         // the largest principal curvature's magnitude
  double dlnb = 0;              // bias slope along w
  double t_coarse = 0;          // the coarse-scale maximum of w . grad L along the line
  double g_coarse = 0;          // bias-corrected w . grad L there
};

BlurEstimator::BlurEstimator(const GaussianSampler& sampler, double fine_scale_mm, int threads)
    : sampler_(sampler),
      volume_(sampler.volume()),
      fine_scale_(fine_scale_mm),
      voxel_length_(sampler.volume().max_spacing()),
      threads_(threads) {}

double BlurEstimator::box_along(const EdgeSample& e) const {
  const Vec3& n = e.normal_local;
  const Vec3& h = volume_.spacing();
  return (n.x * n.x * h.x * h.x + n.y * n.y * h.y * h.y + n.z * n.z * h.z * h.z) / 12.0;
}

double BlurEstimator::total_blur(const EdgeSample& e, const Vec3& beta) const {
  const Vec3& n = e.normal_local;
  return n.x * n.x * beta.x + n.y * n.y * beta.y + n.z * n.z * beta.z;
}

bool BlurEstimator::measure(const Vec3& p, EdgeSample& e) const {
  const ScaleSpaceJet j = sampler_.sample(p, fine_scale_, 1);
  const double g = norm(j.gradient);
  if (!j.inside || !(g > 0)) return false;
  e.origin = p;
  e.w = j.gradient / g;
  e.normal_local = mul_transposed(volume_.direction(), e.w);
  // The isophote's curvature tensor in the tangent plane, from the Hessian at twice the scale.
  const ScaleSpaceJet jc = sampler_.sample(p, 2 * fine_scale_, 2);
  const double gc = norm(jc.gradient);
  if (!(gc > 0)) return false;
  Vec3 u = normalized(cross(e.w, std::abs(e.w.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
  Vec3 v = cross(e.w, u);
  const double kuu = quadratic_form(jc.hessian, u, u) / gc;
  const double kvv = quadratic_form(jc.hessian, v, v) / gc;
  const double kuv = quadratic_form(jc.hessian, u, v) / gc;
  e.h = 0.5 * (kuu + kvv);
  e.curvature2 = kuu * kuu + kvv * kvv + 2 * kuv * kuv;
  const double det = kuu * kvv - kuv * kuv;
  e.curvature4 = det * det;
  const double kappa_max = std::abs(e.h) + std::sqrt(std::max(0.0, e.h * e.h - det));
  // Scales 1.5 and 3 voxels; on small objects 1 and 1.5 (never below one voxel length).
  e.fine = fine_scale_;
  e.coarse = 2 * fine_scale_;
  // The largest principal curvature bounds the fit's range for balls and tubes alike (an rms
  // bound would admit a tube at twice the range: a torus of tube radius 4 read PSF 1 as 1.8).
  e.kappa_max = kappa_max;
  const double kappa2 = kappa_max * kappa_max;
  if (e.coarse * e.coarse * kappa2 >= kMaxScaleCurvature) {
    e.fine = std::max(voxel_length_, fine_scale_ / 1.5);
    e.coarse = fine_scale_;
    if (e.coarse <= e.fine * (1 + 1e-9) || e.coarse * e.coarse * kappa2 >= kMaxScaleCurvature)
      return false;
  }
  // The coarse maximum along the fixed direction: the root of d(w . grad L)/dt = w^T H w.
  auto slope = [&](double t) {
    const ScaleSpaceJet s = sampler_.sample(p + e.w * t, e.coarse, 2);
    return quadratic_form(s.hessian, e.w, e.w);
  };
  double a = 0, b = 0, fa = 0, fb = 0;
  bool bracketed = false;
  for (int k = 0; k < 4 && !bracketed; ++k) {
    a = -0.5 * e.coarse * (k + 1);
    b = -a;
    fa = slope(a);
    fb = slope(b);
    bracketed = fa > 0 && fb < 0;
    if (!bracketed && k == 0) {  // the nearer root first when it lies within half a scale
      const double f0 = slope(0);
      if (fa > 0 && f0 < 0) {
        b = 0, fb = f0, bracketed = true;
      } else if (f0 > 0 && fb < 0) {
        a = 0, fa = f0, bracketed = true;
      }
    }
  }
  if (!bracketed) return false;
  const double tol = 1e-4 * voxel_length_;
  for (int it = 0; it < 50 && b - a > tol; ++it) {
    const double c = 0.5 * (a + b);
    const double fc = slope(c);
    (fc > 0 ? a : b) = c;
  }
  e.t_coarse = 0.5 * (a + b);
  const Vec3 edge = p + e.w * e.t_coarse;
  const ScaleSpaceJet at = sampler_.sample(edge, e.coarse, 1);
  const double g_edge = dot(at.gradient, e.w);
  if (!at.inside || !(g_edge > 0)) return false;
  // Crowding, and the smooth bias slope d(ln b)/dw from the same probes (edge_detector.cpp).
  // On a small object the probes stop at its centre of curvature: its far side is part of
  // the curved-edge model, not a second edge.
  const double k = std::min(kCrowdingProbe * e.coarse, kappa_max > 0 ? 1 / kappa_max : 1e300);
  const ScaleSpaceJet plus = sampler_.sample(edge + e.w * k, e.fine, 1);
  const ScaleSpaceJet minus = sampler_.sample(edge - e.w * k, e.fine, 1);
  if (!plus.inside || !minus.inside) return false;
  const double g_fine = dot(sampler_.sample(edge, e.fine, 1).gradient, e.w);
  const double probe =
      std::max(std::abs(dot(plus.gradient, e.w)), std::abs(dot(minus.gradient, e.w)));
  if (!(g_fine > 0) || probe >= kCrowdingRatio * g_fine) return false;
  // A wall thinner than the probes' reach hides between them: its far edge, of the opposite
  // sign, shows as a falling w . grad L anywhere along the line at the fine scale.
  // Within half the radius of curvature: a small ball's own far side is no wall.
  const double reach = std::min(k, kappa_max > 0 ? 0.5 / kappa_max : k);
  for (int step = 1; step <= kWallScanSteps; ++step)
    for (const double side : {-1.0, 1.0}) {
      const double t = side * reach * step / kWallScanSteps;
      if (dot(sampler_.sample(edge + e.w * t, e.fine, 1).gradient, e.w) < -kWallRatio * g_fine)
        return false;
    }
  // Probes cut short by the curvature still see the edge's own tails: no bias estimate there
  // (a field smooth over the object barely changes across a small one).
  const double dv = plus.value - minus.value;
  const bool probes_on_plateaus = k >= kCrowdingProbe * e.coarse;
  e.dlnb = probes_on_plateaus && std::abs(dv) > 0
               ? (dot(plus.gradient, e.w) - dot(minus.gradient, e.w)) / dv
               : 0;
  if (!(std::abs(e.dlnb) < kMaxBiasSlopePerVoxel / voxel_length_)) return false;
  // L = b u: b u' = L' - (b'/b) L removes the field's own slope from the edge's gradient.
  e.g_coarse = g_edge - e.dlnb * at.value;
  return e.g_coarse > 0;
}

BlurEstimate BlurEstimator::estimate(const std::vector<Vec3>& edge_points) const {
  BlurEstimate out;
  out.candidates = static_cast<int>(edge_points.size());
  std::vector<EdgeSample> samples(edge_points.size());
  std::vector<char> ok(edge_points.size(), 0);
  parallel_for(edge_points.size(), threads_,
               [&](std::size_t i) { ok[i] = measure(edge_points[i], samples[i]); });
  std::vector<EdgeSample> kept;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (ok[i]) kept.push_back(samples[i]);

  // Axes of equal spacing share one blur: in-plane and through-plane on most scans.
  const Vec3& h = volume_.spacing();
  std::array<int, 3> group{0, 0, 0};
  int groups = 0;
  std::array<double, 3> group_spacing{};
  for (int i = 0; i < 3; ++i) {
    int g = -1;
    for (int j = 0; j < i; ++j)
      if (std::abs(h[i] - h[j]) <= 0.01 * std::max(h[i], h[j])) g = group[j];
    if (g < 0) {
      g = groups++;
      group_spacing[g] = h[i];
    }
    group[i] = g;
  }

  Vec3 beta;  // total blur variance per axis (PSF^2 + box); starts at the box alone
  for (int i = 0; i < 3; ++i) beta[i] = h[i] * h[i] / 12.0;
  std::vector<double> b2(kept.size());
  std::vector<char> valid(kept.size());
  std::array<double, 3> group_beta{}, group_error{};
  for (int round = 0; round < kPoolingRounds; ++round) {
    parallel_for(kept.size(), threads_, [&](std::size_t i) {
      const EdgeSample& e = kept[i];
      const double bn2 = total_blur(e, beta);
      const double sc = e.coarse * e.coarse + bn2, sf = e.fine * e.fine + bn2;
      // Each scale's own maximum: the edge lies at the coarse maximum plus its shift.
      const double t_edge = e.t_coarse + blurred_ball_shift(sc, e.h);
      const double t_fine = t_edge - blurred_ball_shift(sf, e.h);
      const ScaleSpaceJet j = sampler_.sample(e.origin + e.w * t_fine, e.fine, 1);
      const double g_fine = dot(j.gradient, e.w) - e.dlnb * j.value;
      // A curved edge's gradient is lower by about 1 - s^2 (k1^2 + k2^2) / 4.
      // The points were placed with no PSF assumed, so they sit psf_n^2 |h| towards the centre
      // of curvature, where the isophotes curve more: K = K_m (I + delta K_m)^-1.
      const double delta = std::max(0.0, bn2 - box_along(e)) * std::abs(e.h);
      const double c = 1 / (1 + delta * std::abs(e.h));
      const double p2 = e.curvature2 * c * c, q2 = e.curvature4 * c * c * c * c;
      const double yc = std::pow(curved_edge_amplitude(sc, p2, q2) / e.g_coarse, 2);
      const double yf = std::pow(curved_edge_amplitude(sf, p2, q2) / g_fine, 2);
      valid[i] =
          j.inside && g_fine > 0 && yc > yf && sc * e.kappa_max * e.kappa_max <= kMaxBlurCurvature;
      const double s1 = e.fine * e.fine, s2 = e.coarse * e.coarse;
      b2[i] = valid[i] ? (s2 * yf - s1 * yc) / (yc - yf) : 0;
    });
    std::vector<double> y;
    std::vector<std::array<double, 3>> x;  // regressors: sum of n_i^2 over each group's axes
    for (std::size_t i = 0; i < kept.size(); ++i) {
      if (!valid[i]) continue;
      y.push_back(b2[i]);
      std::array<double, 3> row{};
      for (int a = 0; a < 3; ++a)
        row[group[a]] += kept[i].normal_local[a] * kept[i].normal_local[a];
      x.push_back(row);
    }
    out.used = static_cast<int>(y.size());
    if (y.size() < static_cast<std::size_t>(kMinPoints)) break;
    const double m = median(y);
    const double spread = kMadToSd * mad(y, m);
    if (groups == 1) {
      group_beta[0] = m;
      group_error[0] = kMedianEfficiency * spread / std::sqrt(static_cast<double>(y.size()));
    } else {
      // Huber IRLS without intercept, from the pooled median.
      std::array<double, 3> coef{m, m, m};
      double scale = spread;
      std::array<std::array<double, 3>, 3> xtx{};
      for (int it = 0; it < 20; ++it) {
        std::vector<double> r(y.size());
        for (std::size_t i = 0; i < y.size(); ++i) {
          double fit = 0;
          for (int g = 0; g < groups; ++g) fit += x[i][g] * coef[g];
          r[i] = y[i] - fit;
        }
        scale = std::max(kMadToSd * mad(r, 0.0), 1e-12);
        xtx = {};
        std::array<double, 3> xty{};
        for (std::size_t i = 0; i < y.size(); ++i) {
          const double wt = std::min(1.0, kHuberTuning * scale / std::max(std::abs(r[i]), 1e-300));
          for (int a = 0; a < groups; ++a) {
            xty[a] += wt * x[i][a] * y[i];
            for (int b = 0; b < groups; ++b) xtx[a][b] += wt * x[i][a] * x[i][b];
          }
        }
        if (!solve(xtx, xty, groups, coef)) break;
      }
      for (int g = 0; g < groups; ++g) {
        group_beta[g] = coef[g];
        std::array<double, 3> unit{}, col{};
        unit[g] = 1;
        group_error[g] = solve(xtx, unit, groups, col) && col[g] > 0
                             ? scale * std::sqrt(col[g])
                             : std::numeric_limits<double>::infinity();
      }
    }
    for (int i = 0; i < 3; ++i) beta[i] = std::max(group_beta[group[i]], h[i] * h[i] / 12.0);
  }

  std::ostringstream warning;
  if (out.used < kMinPoints) {
    warning << "only " << out.used << " of " << out.candidates
            << " edge points are isolated step edges (at least " << kMinPoints << " needed)";
  } else {
    for (int i = 0; i < 3; ++i) {
      const int g = group[i];
      const double limit = kMaxStandardError * group_spacing[g] * group_spacing[g];
      out.standard_error_mm2[i] = group_error[g];
      const double psf2 = beta[i] - h[i] * h[i] / 12.0;
      // Noise widens the spread; an estimate still well clear of zero errs far less than
      // assuming no PSF would (a sphere with PSF 2, noise 20: 4.10 +- 0.052 voxel^2, and
      // -0.24 voxel signed error with no PSF, +0.009 with it). Not where most edge points were left
      // out: on real anatomy (ch2, the CGAL skull: 9-12 % isolated step edges) the few that qualify
      // need not stand for the rest.
      const bool clear_of_zero = psf2 >= kClearOfZero * group_error[g] &&
                                 out.used >= kRepresentativeFraction * out.candidates;
      if (!(group_error[g] <= limit) && !clear_of_zero) {
        if (warning.tellp() == 0)
          warning << "the blur along grid axis " << i << " varies too much between edge points "
                  << "(PSF^2 " << psf2 << " mm^2 from " << out.used << " of " << out.candidates
                  << " points, standard error " << group_error[g] << " mm^2, limit " << limit
                  << ", or PSF^2 at least " << kClearOfZero
                  << " standard errors from at least half the points)";
        continue;
      }
      out.psf_sigma_mm[i] = psf2 > kResolvablePsf2 * h[i] * h[i] ? std::sqrt(psf2) : 0.0;
    }
  }
  out.warning = warning.str();
  return out;
}

}  // namespace refine
