#include "refine/ops/curved_edge_profile.h"

#include <algorithm>
#include <cmath>

namespace refine {
namespace {

// The largest |a_i| k / s the approximation is used at (curved_edge_profile.h): within 9 % of
// the integrated profile up to here, also where one curvature dominates (a cylinder); at
// |a| k = s it is half of it there.
constexpr double kValidCurvatureTimesReach = 0.5;

// The cumulant generating function of t = n + h and its derivatives in theta:
// K(th) = s th^2 / 2 - 1/2 sum ln(1 - a_i th), defined where every a_i th < 1.
struct Cumulants {
  double s, a[2];
  double k0(double th) const {
    return 0.5 * s * th * th - 0.5 * (std::log1p(-a[0] * th) + std::log1p(-a[1] * th));
  }
  double k1(double th) const {
    return s * th + 0.5 * (a[0] / (1 - a[0] * th) + a[1] / (1 - a[1] * th));
  }
  double k2(double th) const {
    const double r0 = a[0] / (1 - a[0] * th), r1 = a[1] / (1 - a[1] * th);
    return s + 0.5 * (r0 * r0 + r1 * r1);
  }
  double k3(double th) const {
    const double r0 = a[0] / (1 - a[0] * th), r1 = a[1] / (1 - a[1] * th);
    return r0 * r0 * r0 + r1 * r1 * r1;
  }
  // The largest theta inside the domain on the positive side, and the smallest on the
  // negative side (infinite where no a_i has that sign).
  double upper() const {
    double u = INFINITY;
    for (double ai : a)
      if (ai > 0) u = std::min(u, 1 / ai);
    return u;
  }
  double lower() const {
    double l = -INFINITY;
    for (double ai : a)
      if (ai < 0) l = std::max(l, 1 / ai);
    return l;
  }
  // Newton on K'(th) = t from 0, kept inside the domain (K' is increasing, K'' > 0).
  double saddle(double t) const {
    const double hi = upper(), lo = lower();
    double th = 0;
    for (int it = 0; it < 50; ++it) {
      const double step = (k1(th) - t) / k2(th);
      double next = th - step;
      if (next >= hi) next = 0.5 * (th + hi);
      if (next <= lo) next = 0.5 * (th + lo);
      if (std::abs(next - th) < 1e-13 * (1 + std::abs(th))) return next;
      th = next;
    }
    return th;
  }
  // ln density at t: K(th) - th t - 1/2 ln(2 pi K''(th)) at the saddle point th.
  double log_density(double t) const {
    const double th = saddle(t);
    return k0(th) - th * t - 0.5 * std::log(2 * M_PI * k2(th));
  }
};

}  // namespace

double curved_edge_tail_asymmetry(double s, double a1, double a2, double k) {
  if (!(s > 0) || !(k > 0) || !std::isfinite(a1) || !std::isfinite(a2) || !std::isfinite(k))
    return 0;
  // Beyond the valid range both a_i are scaled down to it (their ratio kept): the asymmetry
  // then falls short of the profile's, but stays continuous and of the right sign.
  const double reach = std::max(std::abs(a1), std::abs(a2)) * k;
  if (reach > kValidCurvatureTimesReach * s) {
    const double scale = kValidCurvatureTimesReach * s / reach;
    a1 *= scale;
    a2 *= scale;
  }
  if (a1 == 0 && a2 == 0) return 0;
  const Cumulants c{s, {a1, a2}};
  // The maximum: d/dt ln density = -th - K'''(th) / (2 K''(th)^2) = 0 at th(t0), solved in th
  // by the secant method from th = 0 (the flat edge's maximum), each step kept inside the
  // domain as the saddle point's are, then t0 = K'(th).
  auto f = [&](double th) {
    const double k2 = c.k2(th);
    return th + c.k3(th) / (2 * k2 * k2);
  };
  const double hi = c.upper(), lo = c.lower();
  auto inside = [&](double from, double to) {
    if (to >= hi) return 0.5 * (from + hi);
    if (to <= lo) return 0.5 * (from + lo);
    return to;
  };
  double th0 = 0, f0 = f(th0);
  double th1 = inside(th0, -f0);
  for (int it = 0; it < 30; ++it) {
    const double f1 = f(th1);
    if (f1 == f0) break;
    const double next = inside(th1, th1 - f1 * (th1 - th0) / (f1 - f0));
    th0 = th1;
    f0 = f1;
    th1 = next;
    if (std::abs(th1 - th0) < 1e-13 * (1 + std::abs(th1))) break;
  }
  const double t0 = c.k1(th1);
  const double out = c.log_density(t0 + k) - c.log_density(t0 - k);
  return std::isfinite(out) ? out : 0;
}

}  // namespace refine
