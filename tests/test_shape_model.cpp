// The blurred copy of a mesh (blurred_mesh_model.h) and ED's shift beyond first order that it
// gives (edge_detector_shape.cpp), with the bias field borrowed on strongly curved parts
// (edge_detector_bias.cpp): issue 12's ellipsoid, on which the first-order shift alone misses.
#include <gtest/gtest.h>

#include <cmath>

#include "refine/mesh/mesh.h"
#include "refine/ops/blurred_mesh_model.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/anisotropic_scenes.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;
using refine::testing::vertex_error;

namespace {

// |dL/dr| of a ball of radius R blurred by an isotropic Gaussian of variance s2, up to a
// constant factor: the closed form of the radial derivative.
double blurred_ball_gradient(double r, double radius, double s2) {
  const double s = std::sqrt(s2);
  const double a = std::exp(-(r - radius) * (r - radius) / (2 * s2));
  const double b = std::exp(-(r + radius) * (r + radius) / (2 * s2));
  return std::abs(s / (r * r) * (a - b) - radius / (r * s) * (a + b));
}

// The radius of its maximum, by golden section within [lo, hi].
double blurred_ball_maximum(double radius, double s2, double lo, double hi) {
  const double g = (std::sqrt(5.0) - 1) / 2;
  double a = lo, b = hi;
  for (int i = 0; i < 200; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (blurred_ball_gradient(c, radius, s2) > blurred_ball_gradient(d, radius, s2))
      b = d;
    else
      a = c;
  }
  return 0.5 * (a + b);
}

// An irregular mesh (jittered and flipped triangles) with its vertices exactly on a sphere of
// radius R about the origin.
struct SphereMesh {
  std::vector<Triangle> triangles;
  std::vector<Vec3> positions, away;
};
SphereMesh sphere_mesh(double radius, int subdivisions) {
  Ellipsoid e;
  e.centre = {0, 0, 0};
  e.semi_axes = {radius, radius, radius};
  InitialMeshSpec spec;
  spec.subdivisions = subdivisions;
  spec.max_deviation_mm = 0;
  const Mesh m = initial_mesh(e, spec);
  SphereMesh out;
  out.triangles = m.triangles();
  for (const Vec3& p : m.positions()) {
    out.positions.push_back(normalized(p) * radius);
    out.away.push_back(normalized(p));
  }
  return out;
}

Mat3 isotropic(double variance) {
  Mat3 m{};
  for (int a = 0; a < 3; ++a) m[a][a] = variance;
  return m;
}

}  // namespace

TEST(BlurredMeshModel, SphereMaximumIsTheBlurredBallsOwn) {
  const double radius = 8, s2 = 3.333;  // sigma 1.5, PSF 1 and a 1 mm voxel's box
  const SphereMesh s = sphere_mesh(radius, 3);
  const BlurredMeshModel model(s.triangles, {}, s.positions, s.away, 8, 1.5);
  const Mat3 inv = isotropic(1 / s2);
  const double truth = radius - blurred_ball_maximum(radius, s2, radius - 2, radius);
  double sum = 0, worst = 0;
  for (std::size_t v = 0; v < s.positions.size(); ++v) {
    const Vec3 p = s.positions[v], inward = s.away[v] * -1.0;
    const BlurredMeshModel::Support support = model.support(p, 8);
    ASSERT_FALSE(support.open);
    auto slope = [&](double t) {
      const BlurredMeshModel::Jet j = model.jet(p + inward * t, inv, support);
      double out = 0;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) out += j.gradient[b] * inward[a] * j.hessian[a][b];
      return out;
    };
    double a = 0, b = 1.5;
    ASSERT_GT(slope(a), 0);
    ASSERT_LT(slope(b), 0);
    for (int i = 0; i < 50; ++i) (slope(0.5 * (a + b)) > 0 ? a : b) = 0.5 * (a + b);
    const double error = 0.5 * (a + b) - truth;
    sum += std::abs(error);
    worst = std::max(worst, std::abs(error));
  }
  const double mean = sum / static_cast<double>(s.positions.size());
  std::printf("sphere R 8, s 1.83: maximum %.5f mm inside; model mean error %.5f, worst %.5f\n",
              truth, mean, worst);
  // Measured 0.00013 and 0.00021 mm. Flat triangles lie 0.04 mm inside the sphere on average,
  // and patches bent along their own normals leave gaps (the maximum off by 0.002-0.004).
  EXPECT_LE(mean, 0.0005);
  EXPECT_LE(worst, 0.001);
}

TEST(BlurredMeshModel, EnclosesTheSpheresVolume) {
  const double radius = 8;
  const SphereMesh s = sphere_mesh(radius, 3);
  const BlurredMeshModel model(s.triangles, {}, s.positions, s.away, 8, 1.5);
  // A blur so wide that G is 1 everywhere: then tr H(0) = -eps oint y . n dA = -3 eps V.
  const double eps = 1e-12;
  const BlurredMeshModel::Jet j = model.jet({0, 0, 0}, isotropic(eps), model.support({}, 100));
  const double volume = -(j.hessian[0][0] + j.hessian[1][1] + j.hessian[2][2]) / (3 * eps);
  const double exact = 4.0 / 3 * M_PI * radius * radius * radius;
  std::printf("enclosed volume %.4f, sphere %.4f mm^3\n", volume, exact);
  // Measured 0.005 % low; the flat triangles enclose 1.4 % less, patches with gaps 0.7 % more.
  EXPECT_NEAR(volume / exact, 1.0, 1e-4);
  EXPECT_NEAR(j.gradient.x, 0.0, 1e-6 * exact);  // a closed surface's flux of a constant field
}

TEST(BlurredMeshModel, ABorderMakesTheSupportOpen) {
  SphereMesh s = sphere_mesh(8, 2);
  const Vec3 hole = (s.positions[s.triangles[0][0]] + s.positions[s.triangles[0][1]] +
                     s.positions[s.triangles[0][2]]) /
                    3.0;
  s.triangles.erase(s.triangles.begin());
  const BlurredMeshModel model(s.triangles, {}, s.positions, s.away, 4, 1.5);
  EXPECT_TRUE(model.support(hole, 3).open);
  EXPECT_FALSE(model.support(hole * -1.0, 3).open);  // the far side of the sphere
}

namespace {

PhantomSpec ellipsoid_scan(double psf, double bias, double noise) {
  return ellipsoid_on_anisotropic_grid(psf, bias, noise);
}

struct EllipsoidRun {
  refine::testing::SurfaceError all;
  EdgeDetectorStats stats;
  std::vector<Vec3> positions;
  int remainders_kept = 0;  // vertices whose remainder the mesh keeps for the next ED
  double tips_signed = 0;   // where the normal is within 25 degrees of the long axis
};

EllipsoidRun run_ed(const PhantomSpec& spec, EdgeDetectorParams p) {
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.subdivisions = 4;
  ms.max_deviation_mm = 4;
  Mesh m = initial_mesh(spec.objects[0], ms);
  p.max_distance_mm = 4;
  ScaleSpaceEdgeDetector ed(v, p);
  if (p.psf.automatic) ed.estimate_blur(m);
  EllipsoidRun out;
  out.stats = ed.apply(m);
  out.positions = m.positions();
  for (const VertexHandle h : m.vertices())
    out.remainders_kept += std::isfinite(m.shape_remainder(h).mm);
  const Ellipsoid& e = spec.objects[0];
  out.all = vertex_error(m, e);
  int tips = 0;
  for (std::size_t i = 0; i < m.n_vertices(); ++i) {
    const Vec3 q = mul_transposed(e.rotation, m.position(i) - e.centre);
    const Vec3 a = e.semi_axes;
    const Vec3 n = normalized({q.x / (a.x * a.x), q.y / (a.y * a.y), q.z / (a.z * a.z)});
    if (std::abs(n.x) < 0.9) continue;
    out.tips_signed += signed_distance(e, m.position(i));
    ++tips;
  }
  out.tips_signed /= std::max(tips, 1);
  return out;
}

}  // namespace

TEST(ShapeModel, CleanEllipsoidOnAnAnisotropicGrid) {
  EdgeDetectorParams p;  // a known PSF of 0
  const EllipsoidRun with = run_ed(ellipsoid_scan(0, 0, 0), p);
  p.model_shape = false;
  const EllipsoidRun without = run_ed(ellipsoid_scan(0, 0, 0), p);
  std::printf("clean ellipsoid: mean |d| %.4f mm, signed %+.4f (first order alone %.4f, %+.4f)\n",
              with.all.mean_abs, with.all.signed_mean, without.all.mean_abs,
              without.all.signed_mean);
  // Issue 12 asks 0.02 mm. Measured 0.0158 (first order alone 0.0213: the curvature read at
  // twice the scale is not the edge's where it changes, and its poles read +0.02 mm). What is
  // left is mostly near the poles, where the 2 mm slices' terraces move the edge by up to
  // 0.17 mm and neither shift knows of them.
  EXPECT_LE(with.all.mean_abs, 0.02);
  EXPECT_LT(with.all.mean_abs, 0.85 * without.all.mean_abs);
  // Counted, kept for the next ED (none without the model), and the same with one thread.
  EXPECT_GT(with.stats.shape_modelled, 500);
  EXPECT_EQ(without.stats.shape_modelled, 0);
  EXPECT_GE(with.remainders_kept, with.stats.shape_modelled);
  EXPECT_EQ(without.remainders_kept, 0);
  p.model_shape = true;
  p.threads = 1;
  const EllipsoidRun serial = run_ed(ellipsoid_scan(0, 0, 0), p);
  int differences = 0;
  for (std::size_t i = 0; i < serial.positions.size(); ++i)
    differences += !(norm(serial.positions[i] - with.positions[i]) == 0);
  EXPECT_EQ(differences, 0);
}

TEST(ShapeModel, BlurredEllipsoidsTipsGetTheFieldOfTheirNeighbours) {
  EdgeDetectorParams p;
  p.psf = parse_point_spread("1.2");
  const EllipsoidRun r = run_ed(ellipsoid_scan(1.2, 0.15, 0), p);
  std::printf("PSF 1.2, bias 15 %%: mean |d| %.4f mm, signed %+.4f, tips %+.4f\n", r.all.mean_abs,
              r.all.signed_mean, r.tips_signed);
  // Measured 0.0156 mm mean, tips -0.044; without the neighbours' field the tips read
  // -0.095 (no field was corrected there) and the mean 0.023. 1.5x.
  EXPECT_GT(r.stats.bias_borrowed, 100);
  EXPECT_LE(std::abs(r.tips_signed), 0.065);
  EXPECT_LE(r.all.mean_abs, 0.0235);
}

TEST(ShapeModel, IssueTwelvesNoisyEllipsoidWithTheBlurEstimated) {
  EdgeDetectorParams p;
  p.psf.automatic = true;
  const EllipsoidRun r = run_ed(ellipsoid_scan(1.2, 0.15, 5), p);
  std::printf("PSF 1.2, bias 15 %%, noise 5, blur estimated: mean |d| %.4f mm, signed %+.4f\n",
              r.all.mean_abs, r.all.signed_mean);
  // Issue 12's bounds: mean 0.04, |signed| 0.015 mm. Measured 0.0347 and +0.0033 (the first
  // order alone and no field at the tips: 0.0504, +0.0003).
  EXPECT_LE(r.all.mean_abs, 0.04);
  EXPECT_LE(std::abs(r.all.signed_mean), 0.015);
}

TEST(ShapeModel, ASecondEdReusesTheRemaindersWhereNothingMoved) {
  const PhantomSpec spec = ellipsoid_scan(0, 0, 0);
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.subdivisions = 4;
  ms.max_deviation_mm = 4;
  Mesh m = initial_mesh(spec.objects[0], ms);
  EdgeDetectorParams p;
  p.max_distance_mm = 4;
  const ScaleSpaceEdgeDetector ed(v, p);
  const EdgeDetectorStats first = ed.apply(m);
  Mesh again = m, reset = m;
  const EdgeDetectorStats second = ed.apply(again);
  for (const VertexHandle h : reset.vertices()) reset.shape_remainder(h) = ShapeRemainder{};
  const EdgeDetectorStats fresh = ed.apply(reset);
  std::printf("modelled %d, then %d of which %d reused; with none kept %d, %d reused\n",
              first.shape_modelled, second.shape_modelled, second.shape_reused,
              fresh.shape_modelled, fresh.shape_reused);
  EXPECT_EQ(first.shape_reused, 0);
  // The second ED starts where the first placed the vertices: nearly all are placed within a
  // quarter sigma of there, at the same scales.
  EXPECT_GT(second.shape_reused, second.shape_modelled * 9 / 10);
  EXPECT_EQ(fresh.shape_reused, 0);
  EXPECT_GT(fresh.shape_modelled, 0);
  // Reused or computed again, the placements agree (measured: mean 0.0012 mm, largest 0.025).
  double sum = 0, worst = 0;
  for (std::size_t i = 0; i < again.n_vertices(); ++i) {
    const double d = norm(again.position(i) - reset.position(i));
    sum += d;
    worst = std::max(worst, d);
  }
  const double mean = sum / static_cast<double>(again.n_vertices());
  std::printf("reused against recomputed: mean difference %.5f mm, largest %.5f\n", mean, worst);
  EXPECT_LE(mean, 0.005);
  EXPECT_LE(worst, 0.05);
}
