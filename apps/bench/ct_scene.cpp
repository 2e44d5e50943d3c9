#include "ct_scene.h"

#include <cmath>
#include <utility>

#include "refine/mesh/mesh.h"
#include "refine/phantom/phantom.h"

namespace refine::bench {
namespace {

// Icosphere subdivisions that hold the triangle size as n doubles (4x the area: +1 level).
int levels(int n, int at_128) {
  return at_128 + static_cast<int>(std::lround(std::log2(std::max(n, 32) / 128.0)));
}

struct SceneObject {
  Ellipsoid shape;
  int subdivisions = 0;
};

// The scene's five objects for an n x n cross-section, centred at height z (voxels): as many
// as issue 15's scene, so that `--init-components all` has five components to keep.
std::vector<SceneObject> scene_objects(int n, double z, int level_shift) {
  auto object = [&](double x, double y, double semi_x, double semi_y, double semi_z,
                    double intensity, int at_128) {
    SceneObject o;
    o.shape.centre = Vec3{x * n, y * n, z};
    o.shape.semi_axes = Vec3{semi_x, semi_y, semi_z} * static_cast<double>(n);
    o.shape.intensity = intensity;
    o.subdivisions = levels(n, at_128) + level_shift;
    return o;
  };
  return {object(0.38, 0.5, 0.22, 0.30, 0.26, 1000, 5),  // an organ
          object(0.78, 0.5, 0.12, 0.12, 0.12, 600, 4),
          object(0.78, 0.82, 0.08, 0.07, 0.09, 800, 3),  // a lymph-node-sized ellipsoid
          object(0.45, 0.1, 0.045, 0.045, 0.045, 1200, 2),
          object(0.78, 0.2, 0.04, 0.04, 0.04, 1400, 2)};  // a vessel-sized ball
}

// Blur and noise as a CT scanner's, in voxels; stored as a 16-bit scanner stores it (the float
// rendering is freed here).
Volume render_volume(std::array<int, 3> size, double spacing_mm,
                     const std::vector<SceneObject>& objects) {
  PhantomSpec spec;
  spec.size = size;
  spec.spacing = Vec3{spacing_mm, spacing_mm, spacing_mm};
  spec.background = 40;  // soft tissue, HU-like
  spec.psf_sigma_mm = spacing_mm;
  spec.noise_sigma = 20;
  spec.subsamples = 4;
  for (const SceneObject& o : objects) spec.objects.push_back(o.shape);
  return convert_voxels(render_phantom(spec), VoxelType::Int16);
}

CtScene render_scene(std::array<int, 3> size, const std::vector<SceneObject>& objects,
                     double max_deviation_mm) {
  CtScene scene{render_volume(size, 1.0, objects), {}};
  std::uint64_t seed = 7;
  TriangleSoup all;
  for (const SceneObject& o : objects) {
    InitialMeshSpec ms;
    ms.subdivisions = o.subdivisions;
    ms.max_deviation_mm = max_deviation_mm;
    ms.seed = seed++;
    append(all, initial_mesh(o.shape, ms).to_soup());
  }
  scene.initial = Mesh::from_soup(all, "the CT scene's meshes");
  return scene;
}

}  // namespace

CtScene make_ct_scene(int n, double max_deviation_mm, int level_shift) {
  return render_scene({n, n, n}, scene_objects(n, 0.5 * n, level_shift), max_deviation_mm);
}

Volume make_fine_ct_volume(int n, double spacing_mm) {
  std::vector<SceneObject> objects = scene_objects(n, 0.5 * n, 0);
  for (SceneObject& o : objects) {
    o.shape.centre = o.shape.centre * spacing_mm;
    o.shape.semi_axes = o.shape.semi_axes * spacing_mm;
  }
  return render_volume({n, n, n}, spacing_mm, objects);
}

CtScene make_whole_body_scene(int n, int slices, int copies, double max_deviation_mm) {
  std::vector<SceneObject> objects;
  for (int c = 0; c < copies; ++c)
    for (SceneObject& o : scene_objects(n, slices * (c + 0.5) / copies, 0))
      objects.push_back(std::move(o));
  return render_scene({n, n, slices}, objects, max_deviation_mm);
}

}  // namespace refine::bench
