// make-phantom: writes an analytic test volume (sphere, ellipsoid or torus with partial-volume
// intensities, optional PSF blur, bias and noise) and a poor initial mesh whose deviation
// from the true surface is at most D. Defaults reproduce the paper's experiment.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_io.h"
#include "refine/phantom/phantom.h"
#include "refine/phantom/shell.h"
#include "refine/phantom/torus.h"
#include "refine/volume/volume_io.h"

using namespace refine;

namespace {

Mat3 rotation_z(double deg) {
  const double a = deg * M_PI / 180, c = std::cos(a), s = std::sin(a);
  return Mat3{{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "make-phantom: writes the paper's sphere phantom (100^3 voxels, diameter 25, contrast 100)\n"
      "or a variant, and a coarse poor-quality initial mesh that deviates from the true\n"
      "surface by at most --max-deviation. The true surface is analytic.",
      "make-phantom"};
  std::string volume_path, mesh_path, inner_mesh_path, shape = "sphere";
  std::vector<int> size{100, 100, 100};
  std::vector<double> spacing{1, 1, 1}, origin{0, 0, 0}, semi_axes, centre;
  double radius = 12.5, contrast = 100, background = 0, psf = 0, bias = 0, noise = 0;
  double rotate_deg = 0, max_dev = -1, jitter = 0.4, major = 20, minor = 7, tilt_deg = 0;
  double wall = 3, cavity = 300;
  bool dark_inside = false, flip_x = false, as_short = false;
  int subdivisions = 3;
  std::uint64_t seed = 1;
  app.add_option("-o,--output", volume_path,
                 "Volume to write (.nrrd, .nii, .nii.gz, .mha), or a directory ending in / for a "
                 "DICOM series of 16-bit CT slices")
      ->required();
  app.add_option("--mesh", mesh_path, "Initial mesh to write (.off, .obj, .ply, .stl)");
  app.add_option("--shape", shape,
                 "sphere, ellipsoid, torus (genus 1) or shell (a CT-like spherical wall of "
                 "--radius outside, --wall thick: outside --background, wall --background + "
                 "--contrast, cavity --cavity)")
      ->check(CLI::IsMember({"sphere", "ellipsoid", "torus", "shell"}));
  app.add_option("--wall", wall, "Shell: wall thickness (mm)");
  app.add_option("--cavity", cavity, "Shell: cavity (marrow) intensity");
  app.add_option("--inner-mesh", inner_mesh_path,
                 "Shell: initial mesh of the inner surface to write, facing into the cavity");
  app.add_option("--major", major, "Torus: centre to tube centre (mm)");
  app.add_option("--minor", minor, "Torus: tube radius (mm)");
  app.add_option("--tilt", tilt_deg, "Torus: tilt of its axis about x (degrees)");
  app.add_option("--size", size, "Voxels per axis: NX NY NZ")->expected(3);
  app.add_option("--spacing", spacing, "Voxel spacing in mm: SX SY SZ")->expected(3);
  app.add_option("--origin", origin, "World position of voxel (0,0,0) in mm")->expected(3);
  app.add_option("--rotate", rotate_deg, "Rotate the direction matrix about z (degrees)");
  app.add_flag("--flip-x", flip_x, "Flip the first axis of the direction matrix");
  app.add_option("--radius", radius, "Sphere radius (mm)");
  app.add_option("--semi-axes", semi_axes, "Ellipsoid semi-axes (mm): A B C")->expected(3);
  app.add_option("--centre", centre, "Object centre (mm); default: the grid centre")->expected(3);
  app.add_option("--contrast", contrast, "Object minus background intensity");
  app.add_option("--background", background, "Background intensity");
  app.add_flag("--dark-inside", dark_inside, "Object darker than background (inverts contrast)");
  app.add_option("--psf", psf, "Gaussian point-spread function sigma (mm)");
  app.add_option("--bias", bias, "Multiplicative bias amplitude, e.g. 0.2 for +-20 %");
  app.add_option("--noise", noise, "Gaussian noise sigma (intensity units)");
  app.add_option("--seed", seed, "Random seed for noise and the mesh");
  app.add_flag("--short", as_short, "Store voxels as 16-bit integers (CT-like)");
  app.add_option("--max-deviation", max_dev,
                 "D: largest distance (mm) of the initial mesh from the surface; default 3 voxels");
  app.add_option("--subdivisions", subdivisions, "Icosahedron subdivisions of the mesh");
  app.add_option("--jitter", jitter, "Tangential jitter, fraction of the edge length");
  CLI11_PARSE(app, argc, argv);
  try {
    PhantomSpec spec;
    spec.size = {size[0], size[1], size[2]};
    spec.spacing = {spacing[0], spacing[1], spacing[2]};
    spec.origin = {origin[0], origin[1], origin[2]};
    spec.direction = rotation_z(rotate_deg);
    if (flip_x)
      for (int r = 0; r < 3; ++r) spec.direction[r][0] = -spec.direction[r][0];
    spec.background = dark_inside ? background + contrast : background;
    spec.psf_sigma_mm = psf;
    spec.bias_amplitude = bias;
    spec.noise_sigma = noise;
    spec.seed = seed;
    Ellipsoid e;
    const Volume grid(spec.size, spec.spacing, spec.origin, spec.direction);
    e.centre =
        centre.empty()
            ? grid.index_to_world({(size[0] - 1) / 2.0, (size[1] - 1) / 2.0, (size[2] - 1) / 2.0})
            : Vec3{centre[0], centre[1], centre[2]};
    e.semi_axes = shape == "sphere" || semi_axes.empty()
                      ? Vec3{radius, radius, radius}
                      : Vec3{semi_axes[0], semi_axes[1], semi_axes[2]};
    e.intensity = dark_inside ? -contrast : contrast;
    Torus torus;
    CtShell shell;
    if (shape == "shell") {
      if (dark_inside) throw InvalidParameter("--dark-inside does not apply to a shell");
      shell.centre = e.centre;
      shell.outer_radius = radius;
      shell.wall = wall;
      shell.outside = background;
      shell.bone = background + contrast;
      shell.cavity = cavity;
      shell.add_to(spec);
    } else if (shape == "torus") {
      const double a = tilt_deg * M_PI / 180;
      torus.centre = e.centre;
      torus.rotation =
          Mat3{{{1, 0, 0}, {0, std::cos(a), -std::sin(a)}, {0, std::sin(a), std::cos(a)}}};
      torus.major_radius = major;
      torus.minor_radius = minor;
      torus.intensity = e.intensity;
      spec.tori.push_back(torus);
    } else {
      spec.objects.push_back(e);
    }
    Volume v = render_phantom(spec);
    if (as_short)
      for (float& x : v.data()) x = std::round(x);
    if (volume_path.back() == '/')
      write_dicom_series(v, volume_path);
    else
      write_volume(v, volume_path, as_short ? VoxelType::Int16 : VoxelType::Float32);
    std::cout << "volume " << volume_path << ": centre (" << e.centre.x << ", " << e.centre.y
              << ", " << e.centre.z << ") mm, ";
    if (shape == "torus")
      std::cout << "torus radii " << major << " and " << minor << " mm\n";
    else
      std::cout << "semi-axes (" << e.semi_axes.x << ", " << e.semi_axes.y << ", " << e.semi_axes.z
                << ") mm\n";
    auto mesh_spec = [&](std::uint64_t seed_offset) {
      InitialMeshSpec ms;
      ms.subdivisions = subdivisions;
      ms.max_deviation_mm = max_dev >= 0 ? max_dev : 3 * grid.max_spacing();
      ms.tangential_jitter = jitter;
      ms.seed = seed + seed_offset;
      return ms;
    };
    if (!mesh_path.empty()) {
      const InitialMeshSpec ms = mesh_spec(1000);
      const Mesh m = shape == "torus" ? initial_mesh(torus, ms) : initial_mesh(e, ms);
      write_mesh(m, mesh_path);
      std::cout << "mesh " << mesh_path << ": " << m.n_vertices() << " vertices, " << m.n_faces()
                << " triangles, max deviation " << ms.max_deviation_mm << " mm\n";
    }
    if (!inner_mesh_path.empty()) {
      if (shape != "shell") throw InvalidParameter("--inner-mesh needs --shape shell");
      write_mesh(cavity_initial_mesh(shell, mesh_spec(2000)), inner_mesh_path);
      std::cout << "inner mesh " << inner_mesh_path << ": radius " << radius - wall << " mm\n";
    }
  } catch (const std::exception& ex) {
    std::cerr << "make-phantom: " << ex.what() << '\n';
    return 2;
  }
  return 0;
}
