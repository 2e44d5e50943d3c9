// --psf auto (issue 12 part 1): the blur read from the image, and ED's accuracy with it, on
// analytic phantoms from poor initial meshes. Figures in voxels (unit spacing) or mm.
#include <gtest/gtest.h>

#include <cmath>

#include "refine/core/errors.h"
#include "refine/ops/blur_estimator.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/anisotropic_scenes.h"
#include "refine/phantom/phantom.h"
#include "refine/phantom/torus.h"
#include "refine/volume/gaussian_sampler.h"
#include "test_support.h"

using namespace refine;
using refine::testing::vertex_error;

namespace {

struct AutoRun {
  refine::testing::SurfaceError error;
  BlurEstimate estimate;
};

AutoRun run_auto(const PhantomSpec& spec, const InitialMeshSpec& mesh_spec) {
  const Volume v = render_phantom(spec);
  Mesh m = initial_mesh(spec.objects[0], mesh_spec);
  EdgeDetectorParams p;
  p.max_distance_mm = mesh_spec.max_deviation_mm;
  p.psf.automatic = true;
  ScaleSpaceEdgeDetector ed(v, p);
  AutoRun out;
  out.estimate = ed.estimate_blur(m);
  ed.apply(m);
  out.error = vertex_error(m, spec.objects[0]);
  return out;
}

PhantomSpec sphere(double radius, double psf, double noise) {
  PhantomSpec s = paper_sphere_spec();
  s.objects[0].semi_axes = {radius, radius, radius};
  s.psf_sigma_mm = psf;
  s.noise_sigma = noise;
  return s;
}

}  // namespace

TEST(PointSpread, ParsesAutoOneOrThreeSigmas) {
  EXPECT_TRUE(parse_point_spread("auto").automatic);
  const PointSpreadFunction one = parse_point_spread("1.25");
  EXPECT_FALSE(one.automatic);
  EXPECT_EQ(one.sigma_mm.x, 1.25);
  EXPECT_EQ(one.sigma_mm.z, 1.25);
  const PointSpreadFunction three = parse_point_spread("0.6,0.6,1.4");
  EXPECT_EQ(three.sigma_mm.y, 0.6);
  EXPECT_EQ(three.sigma_mm.z, 1.4);
  EXPECT_EQ(format_point_spread(three),
            "0.59999999999999998,0.59999999999999998,1.3999999999999999");
  EXPECT_EQ(parse_point_spread(format_point_spread(three)).sigma_mm.z, 1.4);
  EXPECT_TRUE(parse_point_spread("AUTO").automatic);
  for (const char* bad :
       {"", "1,2", "1,2,3,4", "-1", "nan", "1,,2", "x", "1,2,", "inf", "infinity", "0x1p0"})
    EXPECT_THROW(parse_point_spread(bad), InvalidParameter) << bad;
}

TEST(BlurEstimator, ApplyWithoutAnEstimateIsRefused) {
  const Volume v = render_phantom(sphere(12.5, 1, 0));
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.psf.automatic = true;
  const ScaleSpaceEdgeDetector ed(v, p);
  Mesh m = initial_mesh(paper_sphere_spec().objects[0], {});
  EXPECT_THROW(ed.apply(m), std::logic_error);
}

// A scan blurred beyond the grid's final scale (1.5 voxels here) is detected at its blur;
// below it, and in paper mode or with --final-sigma, the final scale stays as it was.
TEST(BlurEstimator, FinalScaleIsAtLeastTheBlur) {
  const PhantomSpec spec = sphere(14, 2, 5);
  const Volume v = render_phantom(spec);
  auto final_sigma = [&](EdgeMode mode, const Vec3& psf, double final_voxels) {
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    p.mode = mode;
    p.psf.automatic = false;
    p.psf.sigma_mm = psf;
    p.final_sigma_voxels = final_voxels;
    return ScaleSpaceEdgeDetector(v, p).final_sigma_mm();
  };
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Accurate, {0.5, 0.5, 0.5}, 0), 1.5);
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Accurate, {2, 2, 2}, 0), 2.0);
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Accurate, {2.5, 1.8, 3}, 0), 1.8);  // the smallest
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Accurate, {5, 5, 5}, 0), 3.0);      // at most D
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Accurate, {2, 2, 2}, 1.2), 1.2);
  EXPECT_DOUBLE_EQ(final_sigma(EdgeMode::Paper, {2, 2, 2}, 0), 1.0);
  // The estimate sets it too.
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.psf.automatic = true;
  ScaleSpaceEdgeDetector ed(v, p);
  const Mesh mesh = initial_mesh(spec.objects[0], {});
  const Vec3 first = ed.estimate_blur(mesh).psf_sigma_mm;
  EXPECT_NEAR(ed.final_sigma_mm(), first.x, 1e-12);
  EXPECT_GT(ed.final_sigma_mm(), 1.8);
  EXPECT_DOUBLE_EQ(ed.scales_mm(3).back(), ed.final_sigma_mm());  // the capture ends there
  // A second estimate starts again from the grid's scale: the same figure.
  EXPECT_EQ(ed.estimate_blur(mesh).psf_sigma_mm.x, first.x);
}

class EstimatedPsf : public ::testing::TestWithParam<double> {};

TEST_P(EstimatedPsf, WithinAFifthOfAVoxelAndSphereUnbiased) {
  const double psf = GetParam();
  InitialMeshSpec ms;
  const AutoRun r = run_auto(sphere(14, psf, 5), ms);
  std::printf("PSF %.1f: estimate %.3f (%d of %d points); mean |d| %.4f signed %+.4f voxel\n", psf,
              r.estimate.psf_sigma_mm.x, r.estimate.used, r.estimate.candidates, r.error.mean_abs,
              r.error.signed_mean);
  EXPECT_TRUE(r.estimate.warning.empty()) << r.estimate.warning;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.estimate.psf_sigma_mm[i], psf, 0.15);
  // Measured signed +0.0018 / +0.0023 / +0.0037 / +0.0059 and mean 0.0163 / 0.0246 /
  // 0.0391 / 0.0278 at PSF 0.5 / 1 / 1.5 / 2 (seeded noise); 1.5x (the signed bound of PSF 0.5
  // 2x, of PSF 1.5 2.4x). PSF 2 is detected at its
  // blur, 2.03 voxels instead of 1.5 (0.0644 / +0.0103 before); issue 12 asks mean <= 0.06.
  EXPECT_LE(std::abs(r.error.signed_mean), psf < 1.2 ? 0.0036 : 0.009);
  EXPECT_LE(r.error.mean_abs, psf < 0.7 ? 0.025 : psf < 1.2 ? 0.038 : psf < 1.7 ? 0.06 : 0.042);
}
INSTANTIATE_TEST_SUITE_P(Psf, EstimatedPsf, ::testing::Values(0.5, 1.0, 1.5, 2.0));

TEST(BlurEstimator, BiasedBlurredNoisySphere) {
  PhantomSpec s = sphere(12.5, 1, 5);
  s.bias_amplitude = 0.2;
  const AutoRun r = run_auto(s, {});
  std::printf("PSF 1 bias 20%% noise 5: estimate %.3f; mean |d| %.4f signed %+.4f voxel\n",
              r.estimate.psf_sigma_mm.x, r.error.mean_abs, r.error.signed_mean);
  // Measured 0.0198 mean (the README's figure), 1.5x; -0.0016 signed, which the seeded noise
  // leaves near 0: 0.003 adds the clean sphere's whole error (0.0017) to the figure.
  EXPECT_LE(r.error.mean_abs, 0.03);
  EXPECT_LE(std::abs(r.error.signed_mean), 0.003);
}

TEST(BlurEstimator, CleanSphereEstimatesNoPsfAndKeepsItsAccuracy) {
  const AutoRun r = run_auto(paper_sphere_spec(), {});
  EXPECT_EQ(r.estimate.psf_sigma_mm.x, 0.0);
  EXPECT_LE(r.error.mean_abs, 0.0018);
}

class EstimatedPsfBalls : public ::testing::TestWithParam<double> {};

TEST_P(EstimatedPsfBalls, SignedBiasWithoutBeingToldThePsf) {
  const double r = GetParam();
  PhantomSpec s = sphere(r, 1, 0);
  s.size = {48, 48, 48};
  s.objects[0].centre = {23.5, 23.5, 23.5};
  InitialMeshSpec ms;
  ms.max_deviation_mm = std::min(3.0, r / 2);
  ms.subdivisions = r < 6 ? 2 : 3;
  const AutoRun run = run_auto(s, ms);
  std::printf("ball R %.0f: estimate %.3f; signed %+.4f voxel\n", r, run.estimate.psf_sigma_mm.x,
              run.error.signed_mean);
  EXPECT_NEAR(run.estimate.psf_sigma_mm.x, 1.0, 0.15);
  // Measured -0.0271 / +0.0059 / +0.0043 / +0.0017 at R 3 / 5 / 8 / 12 (R 3: -0.0109 of it with
  // the true PSF, the rest its estimate of 0.87); the 0.03 at R 3 and 0.01 at R 5, and
  // about 2x and 3x above.
  EXPECT_LE(std::abs(run.error.signed_mean), r < 4    ? 0.03
                                             : r < 6  ? 0.01
                                             : r < 10 ? 0.0083
                                                      : 0.0053);
}
INSTANTIATE_TEST_SUITE_P(Radii, EstimatedPsfBalls, ::testing::Values(3.0, 5.0, 8.0, 12.0));

// Fewer edge points than the estimate needs: it says so and assumes no PSF rather than a
// wrong one.
TEST(BlurEstimator, TooFewEdgePointsFallBackWithAWarning) {
  InitialMeshSpec ms;
  ms.subdivisions = 1;  // 42 vertices
  const AutoRun run = run_auto(sphere(12.5, 1, 0), ms);
  EXPECT_LT(run.estimate.used, BlurEstimator::kMinPoints);
  EXPECT_NE(run.estimate.warning.find("at least"), std::string::npos) << run.estimate.warning;
  EXPECT_EQ(run.estimate.psf_sigma_mm.x, 0.0);
}

// Noise widens the estimate's spread beyond the study's 0.05 voxel^2; an estimate well clear
// of zero is still used, since assuming no PSF errs by all of it.
TEST(BlurEstimator, NoisyButClearEstimateIsUsed) {
  const AutoRun r = run_auto(sphere(14, 2, 20), {});
  std::printf(
      "PSF 2 noise 20: estimate %.3f (standard error of PSF^2 %.4f); mean |d| %.4f "
      "signed %+.4f voxel\n",
      r.estimate.psf_sigma_mm.x, r.estimate.standard_error_mm2.x, r.error.mean_abs,
      r.error.signed_mean);
  EXPECT_GT(r.estimate.standard_error_mm2.x, BlurEstimator::kMaxStandardError);
  EXPECT_TRUE(r.estimate.warning.empty()) << r.estimate.warning;
  EXPECT_NEAR(r.estimate.psf_sigma_mm.x, 2.0, 0.15);
  // Measured +0.0085 (-0.24 with no PSF assumed).
  EXPECT_LE(std::abs(r.error.signed_mean), 0.03);
}

// The same kind of estimate from a sample most of whose points are no edge (on real anatomy
// 9-12 % qualify): the few that do need not stand for the rest, and no PSF is assumed.
TEST(BlurEstimator, NoisyEstimateFromAFewOfThePointsFallsBack) {
  const PhantomSpec spec = sphere(14, 2, 30);
  const Volume v = render_phantom(spec);
  const Ellipsoid& ball = spec.objects[0];
  std::vector<Vec3> points;
  for (const Vec3& p : initial_mesh(ball, {}).positions())  // on the sphere
    points.push_back(ball.centre + normalized(p - ball.centre) * 14.0);
  const GaussianSampler sampler(v);
  const BlurEstimator estimator(sampler, 1.5, 1);
  const BlurEstimate edges_only = estimator.estimate(points);
  EXPECT_GT(edges_only.standard_error_mm2.x, BlurEstimator::kMaxStandardError);
  EXPECT_NEAR(edges_only.psf_sigma_mm.x, 2.0, 0.2);
  EXPECT_TRUE(edges_only.warning.empty()) << edges_only.warning;
  // As many again in the flat background, a corner of the scan far from the ball.
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n + 10; ++i)
    points.push_back({8.0 + static_cast<double>(i % 10), 8.0 + static_cast<double>(i / 10 % 10),
                      8.0 + static_cast<double>(i / 100)});
  const BlurEstimate mostly_flat = estimator.estimate(points);
  EXPECT_LT(2 * mostly_flat.used, mostly_flat.candidates);
  EXPECT_EQ(mostly_flat.psf_sigma_mm.x, 0.0);
  EXPECT_NE(mostly_flat.warning.find("at least half"), std::string::npos) << mostly_flat.warning;
}

TEST(BlurEstimator, AnisotropicGridGetsInPlaneAndThroughPlaneBlur) {
  const PhantomSpec s = ct_sphere_on_anisotropic_grid({0.6, 0.6, 1.4}, 20, 0.3);
  InitialMeshSpec ms;
  ms.subdivisions = 4;
  ms.max_deviation_mm = 5;
  const AutoRun r = run_auto(s, ms);
  std::printf("0.6x0.6x2.5: estimate %.3f %.3f %.3f mm; mean |d| %.4f signed %+.4f mm\n",
              r.estimate.psf_sigma_mm.x, r.estimate.psf_sigma_mm.y, r.estimate.psf_sigma_mm.z,
              r.error.mean_abs, r.error.signed_mean);
  EXPECT_NEAR(r.estimate.psf_sigma_mm.x, 0.6, 0.15);
  EXPECT_NEAR(r.estimate.psf_sigma_mm.y, 0.6, 0.15);
  EXPECT_NEAR(r.estimate.psf_sigma_mm.z, 1.4, 0.15);
  // Issue 12 asks mean <= 0.03 and |signed| <= 0.01 mm: measured 0.0090 and +0.0082 (with the
  // phantom's PSF applied to its voxels afterwards, 0.0155 and +0.0152); 1.5x the mean, the
  // issue's signed bound (1.2x).
  EXPECT_LE(r.error.mean_abs, 0.0135);
  EXPECT_LE(std::abs(r.error.signed_mean), 0.01);
}

// Tubes bend one way only: the curved-edge amplitude must hold for their largest curvature,
// not an average of two (a tube of radius 4 once read PSF 1 as 1.8, and clean as 0.9).
class EstimatedPsfTori : public ::testing::TestWithParam<double> {};

TEST_P(EstimatedPsfTori, TubesOfAFewVoxels) {
  const double minor = GetParam();
  for (const double psf : {0.0, 1.0}) {
    PhantomSpec s;
    s.size = {48, 48, 48};
    s.objects.clear();
    Torus t;
    t.centre = {23.5, 23.5, 23.5};
    t.major_radius = 11;
    t.minor_radius = minor;
    s.tori = {t};
    s.psf_sigma_mm = psf;
    const Volume v = render_phantom(s);
    InitialMeshSpec ms;
    ms.max_deviation_mm = 1;
    const Mesh start = initial_mesh(t, ms);
    auto run = [&](bool automatic, BlurEstimate* estimate) {
      EdgeDetectorParams p;
      p.max_distance_mm = 1;
      p.psf = {automatic, {psf, psf, psf}};
      ScaleSpaceEdgeDetector ed(v, p);
      if (automatic) *estimate = ed.estimate_blur(start);
      Mesh m = start;
      ed.apply(m);
      return vertex_error(m, t).signed_mean;
    };
    BlurEstimate b;
    const double with_estimate = run(true, &b), with_truth = run(false, nullptr);
    std::printf("torus tube %.0f, PSF %.0f: estimate %.3f; signed %+.4f (true PSF %+.4f) voxel\n",
                minor, psf, b.psf_sigma_mm.x, with_estimate, with_truth);
    EXPECT_NEAR(b.psf_sigma_mm.x, psf, 0.15);
    // ED itself is biased on tubes this thin (with the true PSF +0.172 / +0.019 / +0.008 voxel
    // for tubes 3 / 4 / 6; the first-order shift alone, a blurred ball's, gave +0.27 / +0.08 /
    // +0.015), so the estimate is judged against the true PSF's result.
    // Measured differences 0 (no PSF), 0.0015 / 0.0033 / 0.0014 voxel (tubes 3 / 4 / 6, PSF 1;
    // 0.0027 / 0.0064 / 0.0015 with the first-order shift alone); the bound is 1.5x the
    // largest before.
    EXPECT_LE(std::abs(with_estimate - with_truth), 0.01);
    // The shift beyond first order on tubes: measured at most 0.172 voxel for tube 3 (0.089
    // before its remainder was capped at a tenth of a voxel) and 0.019 for tubes 4 and 6 (the
    // first-order shift alone 0.27 and 0.084); 1.5x.
    EXPECT_LE(std::abs(with_truth), minor < 3.5 ? 0.26 : 0.03);
  }
}
INSTANTIATE_TEST_SUITE_P(Tubes, EstimatedPsfTori, ::testing::Values(3.0, 4.0, 6.0));

// The estimate and the run with it do not depend on the thread count.
TEST(BlurEstimator, IndependentOfTheThreadCount) {
  PhantomSpec s = sphere(12.5, 1, 5);
  s.bias_amplitude = 0.2;
  const Volume v = render_phantom(s);
  const Mesh start = initial_mesh(s.objects[0], {});
  std::vector<Vec3> first;
  Vec3 first_psf;
  for (int threads : {1, 2, 3}) {
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    p.psf.automatic = true;
    p.threads = threads;
    ScaleSpaceEdgeDetector ed(v, p);
    const Vec3 psf = ed.estimate_blur(start).psf_sigma_mm;
    Mesh m = start;
    ed.apply(m);
    if (threads == 1) {
      first = m.positions();
      first_psf = psf;
      continue;
    }
    EXPECT_EQ(psf.x, first_psf.x) << threads;
    EXPECT_EQ(psf.z, first_psf.z) << threads;
    for (std::size_t i = 0; i < first.size(); ++i) {
      ASSERT_EQ(m.position(i).x, first[i].x) << threads << " threads, vertex " << i;
      ASSERT_EQ(m.position(i).y, first[i].y);
      ASSERT_EQ(m.position(i).z, first[i].z);
    }
  }
}
