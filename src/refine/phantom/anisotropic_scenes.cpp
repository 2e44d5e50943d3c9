#include "refine/phantom/anisotropic_scenes.h"

#include <cmath>

#include "refine/volume/volume.h"

namespace refine {
namespace {

Mat3 turned_about_z(double rad) {
  if (rad == 0) return identity3();
  const double co = std::cos(rad), si = std::sin(rad);
  return Mat3{{{co, -si, 0}, {si, co, 0}, {0, 0, 1}}};
}

// `spec`'s grid turned `rad` about z, with `e` centred at voxel index `at` of it.
void place(PhantomSpec& spec, double rad, Ellipsoid e, const Vec3& at) {
  spec.direction = turned_about_z(rad);
  const Volume grid(spec.size, spec.spacing, spec.origin, spec.direction);
  e.centre = grid.index_to_world(at);
  spec.objects = {e};
}

}  // namespace

PhantomSpec ellipsoid_on_anisotropic_grid(double psf_mm, double bias, double noise) {
  PhantomSpec spec;
  spec.size = {96, 72, 26};
  spec.spacing = {0.8, 0.8, 2.0};
  spec.origin = {-31.7, 12.25, 100.5};
  Ellipsoid e;
  e.semi_axes = {30, 20, 12};
  e.rotation = turned_about_z(0.5);
  place(spec, 0.5, e, {47.5, 35.5, 12.5});
  spec.psf_sigma_mm = psf_mm;
  spec.bias_amplitude = bias;
  spec.noise_sigma = noise;
  return spec;
}

PhantomSpec ct_sphere_on_anisotropic_grid(const Vec3& psf_axes_mm, double noise, double turn_rad) {
  PhantomSpec spec;
  spec.size = {64, 64, 20};
  spec.spacing = {0.6, 0.6, 2.5};
  spec.origin = {-12.3, 40.1, -7.7};
  Ellipsoid e;
  e.semi_axes = {15, 15, 15};
  e.intensity = 1000;
  place(spec, turn_rad, e, {31.5, 31.5, 9.5});
  spec.psf_sigma_axes_mm = psf_axes_mm;
  spec.noise_sigma = noise;
  return spec;
}

}  // namespace refine
