#include "refine/ops/wall_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "refine/core/log.h"
#include "refine/core/parallel.h"

namespace refine {
namespace {

constexpr int kMaxIterations = 40;
// Fewer thin-wall vertices than this do not pin down the run's wall density.
constexpr std::size_t kMinProfilesForDensity = 20;
// The blur needs more walls than the density: it and the density trade off on thin ones
// (BLUR-AND-WALLS.md: freed together per vertex they are ill-posed below about 3 voxels), and
// only pooling many profiles separates them.
constexpr std::size_t kMinProfilesForBlur = 50;
// The search for the blur stops at 0.25 % of its range (0.005 voxel for a range of 2 voxels).
constexpr double kBlurTolerance = 0.0025;

double phi(double z) {
  return 0.5 * std::erfc(-z / std::sqrt(2.0));
}
double gauss(double z) {
  return std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
}

// 1 - w H2: the far edge's radius of curvature over the own edge's. Walls as thick as half
// their radius of curvature are solid objects, not walls (a small ball's far side).
double curvature_ratio(const SlabModel& m, double h2) {
  return 1 - (m.e2 - m.e1) * h2;
}
constexpr double kMinCurvatureRatio = 0.5;

struct Residuals {
  double ssr = 0;
  std::array<std::array<double, 4>, 4> jtj{};
  std::array<double, 4> jtr{};
};

Residuals residuals(const WallProfile& p, const SlabModel& m, double c, bool with_jacobian) {
  Residuals out;
  const double s = p.blur_mm, h2 = p.curvature_per_mm;
  const double q = curvature_ratio(m, h2);
  const double h1 = h2 / q;
  const double dh1_dw = h2 * h2 / (q * q);
  for (std::size_t k = 0; k < p.t.size(); ++k) {
    const double z1 = (p.t[k] - m.e1) / s + s * h1;
    const double z2 = (p.t[k] - m.e2) / s + s * h2;
    const double f1 = phi(z1), f2 = phi(z2);
    const double r = m.a + (c - m.a) * f1 + (m.b - c) * f2 - p.value[k];
    out.ssr += r * r;
    if (!with_jacobian) continue;
    const double g1 = (c - m.a) * gauss(z1), g2 = (m.b - c) * gauss(z2);
    const std::array<double, 4> j{1 - f1, f2, g1 * (-1 / s - s * dh1_dw), g1 * s * dh1_dw - g2 / s};
    for (int a = 0; a < 4; ++a) {
      out.jtr[a] += j[a] * r;
      for (int b = 0; b < 4; ++b) out.jtj[a][b] += j[a] * j[b];
    }
  }
  return out;
}

// Solves the 4x4 system by Gaussian elimination with partial pivoting; false if singular.
bool solve4(std::array<std::array<double, 4>, 4> a, std::array<double, 4> b,
            std::array<double, 4>& x) {
  for (int col = 0; col < 4; ++col) {
    int pivot = col;
    for (int r = col + 1; r < 4; ++r)
      if (std::abs(a[r][col]) > std::abs(a[pivot][col])) pivot = r;
    if (!(std::abs(a[pivot][col]) > 0)) return false;
    std::swap(a[col], a[pivot]);
    std::swap(b[col], b[pivot]);
    for (int r = col + 1; r < 4; ++r) {
      const double f = a[r][col] / a[col][col];
      for (int k = col; k < 4; ++k) a[r][k] -= f * a[col][k];
      b[r] -= f * b[col];
    }
  }
  for (int r = 3; r >= 0; --r) {
    double v = b[r];
    for (int k = r + 1; k < 4; ++k) v -= a[r][k] * x[k];
    x[r] = v / a[r][r];
  }
  return true;
}

// The mean of the samples beyond `edge` by more than two blurs on the given side, or the end
// sample when the window holds none there.
double level_beyond(const WallProfile& p, double edge, bool before) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < p.t.size(); ++k)
    if (before ? p.t[k] < edge - 2 * p.blur_mm : p.t[k] > edge + 2 * p.blur_mm) {
      sum += p.value[k];
      ++n;
    }
  if (n == 0) return before ? p.value.front() : p.value.back();
  return sum / n;
}

WallFit levenberg_marquardt(const WallProfile& p, double c) {
  WallFit fit;
  SlabModel& m = fit.model;
  m.e1 = p.far_start_mm;
  m.e2 = p.own_start_mm;
  m.a = level_beyond(p, m.e1, true);
  m.b = level_beyond(p, m.e2, false);
  if (p.t.size() < 8 || curvature_ratio(m, p.curvature_per_mm) < kMinCurvatureRatio) return fit;
  double lambda = 1e-3;
  Residuals r = residuals(p, m, c, true);
  const double tol = 1e-6 * p.voxel_mm;
  for (fit.iterations = 1; fit.iterations <= kMaxIterations; ++fit.iterations) {
    bool improved = false;
    double step = 0;
    while (lambda < 1e12) {
      auto a = r.jtj;
      for (int i = 0; i < 4; ++i) a[i][i] += lambda * std::max(r.jtj[i][i], 1e-12);
      std::array<double, 4> neg{-r.jtr[0], -r.jtr[1], -r.jtr[2], -r.jtr[3]}, d{};
      if (!solve4(a, neg, d)) {
        lambda *= 10;
        continue;
      }
      SlabModel trial{m.a + d[0], m.b + d[1], m.e1 + d[2], m.e2 + d[3]};
      // Edges that cross or a wall as thick as its radius of curvature: outside the model.
      if (trial.e2 > trial.e1 && curvature_ratio(trial, p.curvature_per_mm) >= kMinCurvatureRatio) {
        const double ssr = residuals(p, trial, c, false).ssr;
        if (ssr <= r.ssr) {
          m = trial;
          step = std::max(std::abs(d[2]), std::abs(d[3]));
          improved = true;
          lambda = std::max(lambda * 0.1, 1e-9);
          break;
        }
      }
      lambda *= 10;
    }
    if (!improved) {  // no step lowers the residual: at the minimum (or stuck)
      fit.converged = lambda >= 1e12;
      break;
    }
    r = residuals(p, m, c, true);
    if (step < tol) {
      fit.converged = true;
      break;
    }
  }
  fit.rms = std::sqrt(r.ssr / static_cast<double>(p.t.size()));
  return fit;
}

}  // namespace

double slab_value(const SlabModel& m, double c, double s, double h2, double t) {
  const double h1 = h2 / curvature_ratio(m, h2);
  return m.a + (c - m.a) * phi((t - m.e1) / s + s * h1) + (m.b - c) * phi((t - m.e2) / s + s * h2);
}

// The guards (BLUR-AND-WALLS.md section 3), each a way a fit can look converged and be wrong:
//  - the edges between the two starting maxima, which the edges' mutual push sets apart
//    (a quarter blur of slack for noise on walls thick enough to push little);
//  - both edges 1.5 blurs inside the window, so that each is seen with both its levels;
//  - a wall of at least 0.2 voxel, denser than both sides (it is the bright object's);
//  - residuals within 3 noise SD (plus 1 % of the contrast: the model is not exact on clean
//    data either).
WallFit fit_wall(const WallProfile& p, double c) {
  WallFit fit = levenberg_marquardt(p, c);
  if (!fit.converged) return fit;
  const SlabModel& m = fit.model;
  const double slack = 0.25 * p.blur_mm;
  const double window = 1.5 * p.blur_mm;
  const double contrast = c - std::min(m.a, m.b);
  fit.accepted = m.e1 >= p.far_start_mm - slack && m.e2 <= p.own_start_mm + slack &&
                 m.e1 >= p.t.front() + window && m.e2 <= p.t.back() - window &&
                 fit.thickness_mm() > 0.2 * p.voxel_mm && c > m.a && c > m.b &&
                 fit.rms < 3 * p.noise_sd + 0.01 * contrast;
  return fit;
}

namespace {

struct GoldenSection {
  double at = 0;     // the middle of the final bracket
  double value = 0;  // the lower of the two last function values
};

// Golden-section search for a minimum of f on [a, b], down to a bracket of `tolerance`.
template <class F>
GoldenSection golden_section(F&& f, double a, double b, double tolerance) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  while (b - a > tolerance) {
    if (f1 <= f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  return {0.5 * (a + b), std::min(f1, f2)};
}

}  // namespace

std::optional<WallDensityEstimate> estimate_wall_density(
    const std::vector<std::shared_ptr<const WallProfile>>& all, int threads,
    std::size_t max_profiles) {
  std::vector<const WallProfile*> used;
  for (const auto& p : all)
    if (p) used.push_back(p.get());
  if (used.size() < kMinProfilesForDensity) return std::nullopt;
  if (used.size() > max_profiles) {
    std::vector<const WallProfile*> strided(max_profiles);
    for (std::size_t i = 0; i < max_profiles; ++i)
      strided[i] = used[i * used.size() / max_profiles];
    used = std::move(strided);
  }
  // A thin wall's blurred peak falls far below its density (to a third for one voxel at PSF 1),
  // so the search runs up to four times the peak's height above the darker level; a thick
  // wall's peak is its density plus the noise of the brightest sample, so it starts below.
  std::vector<double> peak, floor;
  for (const WallProfile* p : used) {
    peak.push_back(*std::max_element(p->value.begin(), p->value.end()));
    floor.push_back(std::min(p->value.front(), p->value.back()));
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double top = median(peak), dark = median(floor);
  if (!(top > dark)) return std::nullopt;
  const double lo = dark + 0.8 * (top - dark), hi = dark + 4 * (top - dark);
  // A vertex that fits badly at every density (not a wall after all) adds a constant, not a
  // pull: its squared residuals are capped at 9 noise SD^2 per sample.
  std::vector<double> ssr(used.size());
  auto total = [&](double c) {
    parallel_for(used.size(), threads, [&](std::size_t i) {
      const WallProfile& p = *used[i];
      const WallFit f = levenberg_marquardt(p, c);
      const double n = static_cast<double>(p.t.size());
      const double cap = n * std::pow(3 * p.noise_sd + 0.01 * (lo - dark), 2);
      ssr[i] = f.converged ? std::min(f.rms * f.rms * n, cap) : cap;
    });
    double sum = 0;
    for (double x : ssr) sum += x;  // fixed order: independent of the thread count
    return sum;
  };
  const GoldenSection search = golden_section(total, lo, hi, 1e-4 * (lo - dark));
  const double c = search.at;
  // A minimum at the end of the range is no estimate.
  if (c > hi - 0.01 * (hi - lo) || c < lo + 1e-3 * (hi - lo)) return std::nullopt;
  return WallDensityEstimate{c, static_cast<int>(used.size()), total(c)};
}

std::optional<WallBlurEstimate> estimate_blur_from_walls(
    const std::vector<std::shared_ptr<const WallProfile>>& all, double max_psf_mm, int threads,
    std::size_t max_profiles) {
  std::vector<std::shared_ptr<const WallProfile>> used;
  for (const auto& p : all)
    if (p) used.push_back(p);
  if (used.size() < kMinProfilesForBlur) return std::nullopt;
  if (used.size() > max_profiles) {
    std::vector<std::shared_ptr<const WallProfile>> strided(max_profiles);
    for (std::size_t i = 0; i < max_profiles; ++i)
      strided[i] = used[i * used.size() / max_profiles];
    used = std::move(strided);
  }
  // The profiles again with blur s^2 + psf^2: the PSF adds to the box and pre-blur along the
  // normal (isotropic here; walls do not tell the axes apart).
  auto fit_at = [&](double psf) -> std::optional<WallDensityEstimate> {
    std::vector<std::shared_ptr<const WallProfile>> blurred;
    for (const auto& p : used) {
      auto q = std::make_shared<WallProfile>(*p);
      q->blur_mm = std::sqrt(p->blur_mm * p->blur_mm + psf * psf);
      blurred.push_back(std::move(q));
    }
    return estimate_wall_density(blurred, threads, max_profiles);
  };
  auto residual = [&](double psf) {
    const auto d = fit_at(psf);
    return d ? d->residual : std::numeric_limits<double>::infinity();
  };
  const GoldenSection search = golden_section(residual, 0, max_psf_mm, kBlurTolerance * max_psf_mm);
  const double psf = search.at;
  // At the upper end, or where no density fitted at all (every residual infinite, which the
  // search would follow down to 0), there is no estimate.
  if (psf > (1 - 2 * kBlurTolerance) * max_psf_mm || !std::isfinite(search.value))
    return std::nullopt;
  const auto d = fit_at(psf);
  if (!d) return std::nullopt;
  return WallBlurEstimate{psf < 2 * kBlurTolerance * max_psf_mm ? 0.0 : psf, d->density,
                          d->profiles_used};
}

WallPlacements place_on_walls(const std::vector<std::shared_ptr<const WallProfile>>& profiles,
                              int threads, const std::optional<WallDensityEstimate>& known) {
  WallPlacements out;
  out.at.resize(profiles.size());
  for (const auto& p : profiles) out.candidates += p != nullptr;
  if (out.candidates == 0) return out;
  out.density = known ? known : estimate_wall_density(profiles, threads);
  if (!out.density) {
    logger()->info(
        "thin walls: {} vertices with a second edge behind, too few or too varied to "
        "estimate the wall density; left where ED put them",
        out.candidates);
    return out;
  }
  const double c = out.density->density;
  parallel_for(profiles.size(), threads, [&](std::size_t v) {
    if (!profiles[v]) return;
    const WallProfile& p = *profiles[v];
    const WallFit f = fit_wall(p, c);
    if (f.accepted) out.at[v] = WallPlacement{p.origin + p.normal * f.model.e2, f.thickness_mm()};
  });
  int placed = 0;
  for (const auto& x : out.at) placed += x.has_value();
  logger()->info(
      "thin walls: {} vertices with a second edge behind, wall density {:.6g} ({} {}), {} "
      "fitted",
      out.candidates, c, known ? "kept from the run's first estimate, over" : "from",
      out.density->profiles_used, placed);
  return out;
}

}  // namespace refine
