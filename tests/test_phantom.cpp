// The analytic phantoms' point-spread function (phantom.h): a scanner blurs the object before
// its detectors integrate it over their voxels, so a voxel holds the box average of the blurred
// object. A PSF under one voxel applied to the voxels afterwards cannot give that.
#include <gtest/gtest.h>

#include <cmath>

#include "refine/phantom/phantom.h"

using namespace refine;

namespace {

// The box average over [a, b] of Phi((x0 - x) / s): (s / (b - a)) (F(u_a) - F(u_b)),
// F(u) = u Phi(u) + phi(u), u = (x0 - x) / s.
double box_averaged_blurred_step(double x0, double a, double b, double s) {
  auto F = [](double u) {
    return u * 0.5 * std::erfc(-u / std::sqrt(2.0)) + std::exp(-0.5 * u * u) / std::sqrt(2 * M_PI);
  };
  return s / (b - a) * (F((x0 - a) / s) - F((x0 - b) / s));
}

// The largest difference (in units of the contrast) along the grid's x axis between the
// rendered voxels and the box average of the blurred step, for a sphere so large that its
// pole is a plane across the few voxels looked at, its edge at `phase` of a voxel past a
// voxel centre. The PSF along x is `psf_mm`; x is the axis the phantom integrates exactly.
double largest_profile_error(double psf_mm, double phase) {
  PhantomSpec spec;
  spec.size = {24, 6, 6};
  spec.spacing = {2.5, 1, 1};
  spec.origin = {-30, 4, -7};
  spec.psf_sigma_axes_mm = {psf_mm, 0, 0};
  const double radius = 1000, contrast = 1000;
  const double pole = spec.origin.x + spec.spacing.x * (11 + phase);
  Ellipsoid e;
  e.centre = {pole - radius, spec.origin.y + 2.5, spec.origin.z + 2.5};
  e.semi_axes = {radius, radius, radius};
  e.intensity = contrast;
  spec.objects.push_back(e);
  const Volume v = render_phantom(spec);
  double worst = 0;
  for (int i = 4; i < 20; ++i) {
    const double x = spec.origin.x + spec.spacing.x * i;
    const double expected = box_averaged_blurred_step(pole, x - 1.25, x + 1.25, psf_mm);
    worst = std::max(worst, std::abs(v.at(i, 2, 2) / contrast - expected));
  }
  return worst;
}

}  // namespace

TEST(Phantom, APsfUnderTwoVoxelsBlursTheObjectBeforeItsVoxelsIntegrateIt) {
  // 1.25, 1.4, 2.5 and 3 mm on 2.5 mm voxels: 0.5, 0.56, 1 and 1.2 voxels. A discrete Gaussian
  // of the partial-volume voxels misses the box average by up to 7 % of the contrast at 0.56
  // voxel and 1.3 % at 1.2, depending on where the edge falls within its voxel; rendered finer,
  // by under 0.5 %.
  for (double psf : {1.25, 1.4, 2.5, 3.0})
    for (double phase : {0.0, 0.2, 0.5, 0.8}) {
      const double error = largest_profile_error(psf, phase);
      std::printf("PSF %.2f voxel, edge %.1f voxel past a centre: largest error %.5f\n", psf / 2.5,
                  phase, error);
      EXPECT_LT(error, 5e-3) << "PSF " << psf << " mm, phase " << phase;
    }
}

TEST(Phantom, AWiderPsfIsTheVoxelsOwnGaussian) {
  // From two voxels on, the sampled Gaussian of the voxels is the scanner's to under 0.5 % (no
  // finer rendering).
  for (double phase : {0.0, 0.5}) {
    const double error = largest_profile_error(6.0, phase);
    std::printf("PSF 2.4 voxel, edge %.1f voxel past a centre: largest error %.5f\n", phase, error);
    EXPECT_LT(error, 5e-3);
  }
}

TEST(Phantom, TheBiasFieldFollowsTheVoxelsWhereTheObjectIsRenderedFiner) {
  // A scan with no object: its voxels are the background times the bias field at their own
  // index (b = 1 + A sin(pi (2 xi + eta - 1))), blurred; with a PSF under two voxels the field
  // is sampled at the finer voxels, each at its place in the coarse grid. A field taken at the
  // finer voxels' own indices would be off by its slope times up to a voxel (about 1 %).
  PhantomSpec spec;
  spec.size = {60, 50, 8};
  spec.spacing = {0.8, 1.1, 2.5};
  spec.origin = {-20, 3, 40};
  spec.background = 100;
  spec.bias_amplitude = 0.2;
  spec.psf_sigma_axes_mm = {0.4, 0.5, 1.4};  // 0.5, 0.45 and 0.56 voxel: 4 times finer
  const Volume v = render_phantom(spec);
  double worst = 0;
  for (int k = 0; k < spec.size[2]; ++k)
    for (int j = 3; j < spec.size[1] - 3; ++j)
      for (int i = 3; i < spec.size[0] - 3; ++i) {
        const double xi = double(i) / (spec.size[0] - 1), eta = double(j) / (spec.size[1] - 1);
        const double expected = 100 * (1 + 0.2 * std::sin(M_PI * (2 * xi + eta - 1)));
        worst = std::max(worst, std::abs(v.at(i, j, k) - expected) / expected);
      }
  std::printf("bias field with a finer rendering: largest relative error %.2e\n", worst);
  EXPECT_LT(worst, 2e-3);  // the field's own curvature over a voxel and the blur: 6e-4
}
