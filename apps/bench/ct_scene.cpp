#include "ct_scene.h"

#include <cmath>

#include "refine/mesh/mesh.h"
#include "refine/phantom/phantom.h"

namespace refine::bench {
namespace {

// Icosphere subdivisions that hold the triangle size as n doubles (4x the area: +1 level).
int levels(int n, int at_128) {
  return at_128 + static_cast<int>(std::lround(std::log2(std::max(n, 32) / 128.0)));
}

}  // namespace

CtScene make_ct_scene(int n, double max_deviation_mm, int level_shift) {
  PhantomSpec spec;
  spec.size = {n, n, n};
  spec.background = 40;  // soft tissue, HU-like
  spec.psf_sigma_mm = 1;
  spec.noise_sigma = 20;
  spec.subsamples = 4;
  auto object = [&](Vec3 centre, Vec3 semi_axes, double intensity) {
    Ellipsoid e;
    e.centre = centre * static_cast<double>(n);
    e.semi_axes = semi_axes * static_cast<double>(n);
    e.intensity = intensity;
    return e;
  };
  const Ellipsoid large = object({0.38, 0.5, 0.5}, {0.22, 0.30, 0.26}, 1000);  // an organ
  const Ellipsoid medium = object({0.78, 0.5, 0.5}, {0.12, 0.12, 0.12}, 600);
  const Ellipsoid small =
      object({0.78, 0.2, 0.5}, {0.04, 0.04, 0.04}, 1400);  // a vessel-sized ball
  spec.objects = {large, medium, small};
  CtScene scene{render_phantom(spec), {}};
  for (float& x : scene.volume.data()) x = std::round(x);  // what a 16-bit scanner stores
  const std::pair<const Ellipsoid*, int> parts[] = {{&large, levels(n, 5) + level_shift},
                                                    {&medium, levels(n, 4) + level_shift},
                                                    {&small, levels(n, 2) + level_shift}};
  std::uint64_t seed = 7;
  TriangleSoup all;
  for (const auto& [e, subdivisions] : parts) {
    InitialMeshSpec ms;
    ms.subdivisions = subdivisions;
    ms.max_deviation_mm = max_deviation_mm;
    ms.seed = seed++;
    append(all, initial_mesh(*e, ms).to_soup());
  }
  scene.initial = Mesh::from_soup(all, "the CT scene's meshes");
  return scene;
}

}  // namespace refine::bench
