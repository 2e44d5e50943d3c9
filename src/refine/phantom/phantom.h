#pragma once
// Analytic phantoms: volumes rendered from ellipsoids with exact partial-volume sampling
// (exact along one grid axis, midpoint rule over the other two), optional PSF blur of the
// object before its voxels integrate it (rendered finer where the PSF is under two voxels),
// multiplicative bias and Gaussian noise; and poor initial meshes whose deviation from the
// true surface is bounded by a known D. The truth is the analytic surface itself, so tests
// measure accuracy against it to machine precision.
#include <cstdint>
#include <vector>

#include "refine/volume/volume.h"

namespace refine {

class Mesh;

struct Ellipsoid {
  Vec3 centre;              // world mm
  Vec3 semi_axes{1, 1, 1};  // mm, along the columns of `rotation`
  Mat3 rotation = identity3();
  double intensity = 100;  // added to the background inside
};

// A genus-1 object with convex and saddle-shaped parts (functions in torus.h).
struct Torus {
  Vec3 centre;                  // world mm
  Mat3 rotation = identity3();  // its axis is the third column
  double major_radius = 20;     // centre to tube centre, mm
  double minor_radius = 6;      // tube radius, mm
  double intensity = 100;       // added to the background inside
};

struct PhantomSpec {
  std::array<int, 3> size{100, 100, 100};
  Vec3 spacing{1, 1, 1};
  Vec3 origin{0, 0, 0};
  Mat3 direction = identity3();
  double background = 0;
  std::vector<Ellipsoid> objects;  // must not overlap
  std::vector<Torus> tori;         // nor these
  // Gaussian point-spread function: each voxel holds the box average of the blurred object.
  double psf_sigma_mm = 0;
  Vec3 psf_sigma_axes_mm{0, 0, 0};  // per grid axis, overriding psf_sigma_mm when not all 0
  double bias_amplitude = 0;        // b = 1 + A sin(pi (2 xi + eta - 1)), xi, eta in [0, 1]
  double noise_sigma = 0;           // additive Gaussian noise, intensity units
  std::uint64_t seed = 1;
  int subsamples = 10;  // per axis, over the two axes integrated numerically
};

// The paper's experiment: 100^3 unit voxels, a sphere of diameter 25 at the centre,
// contrast 100 on a background of 0.
PhantomSpec paper_sphere_spec();

Volume render_phantom(const PhantomSpec& spec);

// Signed distance (mm) from p to the ellipsoid's surface, negative inside. Exact up to
// 1e-12 relative (Eberly's root-finding of the closest-point equation).
double signed_distance(const Ellipsoid& e, const Vec3& p);

struct InitialMeshSpec {
  int subdivisions = 3;            // icosahedron subdivisions (3: 642 vertices)
  double max_deviation_mm = 3;     // D: no vertex is farther than this from the surface
  double tangential_jitter = 0.4;  // fraction of the edge length; spoils triangle quality
  double flip_fraction = 0.2;      // random edge flips per triangle; spoils valences
  std::uint64_t seed = 7;
};

// A closed genus-0 mesh around the ellipsoid with normal deviations in [-D, D] (a smooth
// pattern plus per-vertex noise) and tangentially jittered vertices.
Mesh initial_mesh(const Ellipsoid& e, const InitialMeshSpec& spec);

}  // namespace refine
