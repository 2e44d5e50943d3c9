// The skewed gradient profile of a curved, blurred edge (curved_edge_profile.h): the saddle-point
// asymmetry against the profile integrated numerically, and what taking it out of the bias
// estimate does to a clean ball, which has no bias field to read.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "refine/mesh/mesh.h"
#include "refine/ops/curved_edge_profile.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;

namespace {

// g(t) = E[phi_s(t - 1/2 (a1 u1^2 + a2 u2^2))] by the midpoint rule over u in [-9, 9]^2.
double profile(double t, double s, double a1, double a2) {
  constexpr int n = 361;
  const double du = 18.0 / n;
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double u1 = -9 + (i + 0.5) * du;
    for (int j = 0; j < n; ++j) {
      const double u2 = -9 + (j + 0.5) * du;
      const double h = 0.5 * (a1 * u1 * u1 + a2 * u2 * u2);
      sum += std::exp(-0.5 * (u1 * u1 + u2 * u2) - (t - h) * (t - h) / (2 * s));
    }
  }
  return sum * du * du / (2 * M_PI * std::sqrt(2 * M_PI * s));
}

// ln g(t0 + k) - ln g(t0 - k) with t0 the profile's maximum (golden-section search).
double integrated_asymmetry(double s, double a1, double a2, double k) {
  double lo = -3, hi = 3;
  const double r = 0.5 * (std::sqrt(5.0) - 1);
  while (hi - lo > 1e-7) {
    const double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
    if (profile(x1, s, a1, a2) > profile(x2, s, a1, a2))
      hi = x2;
    else
      lo = x1;
  }
  const double t0 = 0.5 * (lo + hi);
  return std::log(profile(t0 + k, s, a1, a2) / profile(t0 - k, s, a1, a2));
}

}  // namespace

TEST(CurvedEdgeProfile, FlatEdgeIsSymmetricAndPatchesBeyondTheModelAreScaledToIt) {
  EXPECT_EQ(curved_edge_tail_asymmetry(4, 0, 0, 5), 0.0);
  EXPECT_EQ(curved_edge_tail_asymmetry(0, 0.3, 0.3, 5), 0.0);  // no blur: nothing to model
  // Beyond |a| k = s / 2 the curvatures are scaled down to it: the same value as at the bound,
  // continuous across it.
  const double at_bound = curved_edge_tail_asymmetry(1, 0.2, 0.05, 2.5);
  EXPECT_GT(at_bound, 0.0);
  EXPECT_NEAR(curved_edge_tail_asymmetry(1, 0.4, 0.1, 2.5), at_bound, 1e-12);
  EXPECT_NEAR(curved_edge_tail_asymmetry(1, 0.2001, 0.05, 2.5), at_bound, 1e-3 * at_bound);
  // Far beyond, where the secant's first step once left the domain (-1.96 for an integrated
  // -0.23): the sign of the dominant curvature, and no more than at the bound.
  const double far = curved_edge_tail_asymmetry(1, -24, 2.81, 2.5);
  EXPECT_LT(far, 0.0);
  EXPECT_LT(std::abs(far), 0.23);
}

TEST(CurvedEdgeProfile, ConvexTailIsHeavierOnTheBrightSide) {
  // A surface bending towards the bright side (a bright ball) puts more of the blurred edge
  // there; a concave one the other way.
  EXPECT_GT(curved_edge_tail_asymmetry(4, 0.2, 0.1, 5), 0.0);
  EXPECT_LT(curved_edge_tail_asymmetry(4, -0.2, -0.1, 5), 0.0);
}

TEST(CurvedEdgeProfile, SaddlePointFollowsTheIntegratedProfile) {
  struct Row {
    double s, a1, a2, k, tolerance;  // relative
  };
  // A ball's pole at the anisotropic sphere's blur (s 6.8 mm^2, R 15 mm), the same with
  // unequal tangential blur, an isotropic 1 mm grid's ball, a saddle, a concave patch, a
  // cylinder and a patch whose curvatures differ fivefold, each within |a| k <= s / 2.
  // Measured relative errors: 3, 5, 0.4, 5, 2, 8, 7 %.
  for (const Row& r :
       {Row{6.77, 0.44, 0.44, 6.5, 0.1}, Row{8.73, 0.44, 0.58, 7.2, 0.1},
        Row{2.33, 0.15, 0.15, 3.8, 0.1}, Row{4, 0.35, -0.15, 5, 0.1}, Row{4, -0.3, -0.3, 5, 0.1},
        Row{1, 0.2, 0, 2.5, 0.12}, Row{6.77, 0.5, 0.1, 6.5, 0.12}}) {
    const double exact = integrated_asymmetry(r.s, r.a1, r.a2, r.k);
    const double model = curved_edge_tail_asymmetry(r.s, r.a1, r.a2, r.k);
    std::printf("s %.2f a %.2f %.2f k %.1f: integrated %.5f, saddle point %.5f\n", r.s, r.a1, r.a2,
                r.k, exact, model);
    EXPECT_GT(std::abs(exact), 0.005);
    EXPECT_NEAR(model, exact, r.tolerance * std::abs(exact));
  }
}

TEST(CurvedEdgeProfile, CleanBallReadsNoBiasField) {
  // Ball R 12 voxels, PSF 1 (given), no field and no noise: the bias estimate read the edge's
  // own skewed tails as a field and pushed the mesh out (signed +0.0024 voxel; +0.0009 with
  // the bias correction off). Measured now +0.0011.
  PhantomSpec spec = paper_sphere_spec();
  spec.size = {48, 48, 48};
  spec.objects[0].centre = {23.5, 23.5, 23.5};
  spec.objects[0].semi_axes = {12, 12, 12};
  spec.psf_sigma_mm = 1;
  InitialMeshSpec ms;
  ms.max_deviation_mm = 3;
  ms.subdivisions = 3;
  const Volume v = render_phantom(spec);
  Mesh m = initial_mesh(spec.objects[0], ms);
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.psf.automatic = false;
  p.psf.sigma_mm = {1, 1, 1};
  ScaleSpaceEdgeDetector(v, p).apply(m);
  const auto e = refine::testing::vertex_error(m, spec.objects[0]);
  std::printf("ball R 12, PSF 1: signed %+.4f voxel, mean |d| %.4f\n", e.signed_mean, e.mean_abs);
  EXPECT_LE(std::abs(e.signed_mean), 0.0018);
}
