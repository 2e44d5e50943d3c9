// refine-accuracy: ED alone on analytic phantoms, from poor initial meshes, with the blur
// estimated from the image (--psf auto), given at its true value, or assumed 0; prints the
// signed and absolute vertex error against the analytic surface and the blur estimate.
// These are the accuracy figures of issue 12 and the README; the tests assert their limits.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/anisotropic_scenes.h"
#include "refine/phantom/phantom.h"

using namespace refine;

namespace {

struct Case {
  std::string name;
  PhantomSpec spec;
  InitialMeshSpec mesh;
  double capture_mm = 0;
  Vec3 true_psf_mm;  // per grid axis
};

struct Outcome {
  double mean_abs = 0, signed_mean = 0, max_travel = 0;
  // Signed error by the surface normal's angle to the grid's third axis: equator
  // (|n_k| < 1/3), middle, pole (|n_k| > 2/3); where anisotropic blur shows.
  std::array<double, 3> zone_signed{};
  std::array<int, 3> zone_count{};
  Vec3 psf;
  int used = 0;
  int held_back = 0, crossing_pairs = 0;
  std::string warning;
};

bool g_bias_correction = true;
int g_worst = 0;
bool g_crossing_guard = true;
bool g_curvature_correction = true;
bool g_shape_model = true;
double g_final_sigma_voxels = 0;

Outcome run(const Case& c, const Volume& v, const Mesh& initial, const std::string& psf_mode) {
  EdgeDetectorParams p;
  p.correct_bias = g_bias_correction;
  p.correct_curvature = g_curvature_correction;
  p.model_shape = g_shape_model;
  p.prevent_crossings = g_crossing_guard;
  p.max_distance_mm = c.capture_mm;
  p.final_sigma_voxels = g_final_sigma_voxels;
  if (psf_mode == "auto") {
    p.psf.automatic = true;
  } else {
    p.psf.automatic = false;
    p.psf.sigma_mm = psf_mode == "true" ? c.true_psf_mm : Vec3{};
  }
  ScaleSpaceEdgeDetector ed(v, p);
  Outcome out;
  if (p.psf.automatic) {
    const BlurEstimate& b = ed.estimate_blur(initial);
    out.used = b.used;
    out.warning = b.warning;
  }
  out.psf = ed.psf_sigma_mm();
  Mesh m = initial;
  out.held_back = ed.apply(m).held_back;
  out.crossing_pairs = count_self_intersections(m);
  const Ellipsoid& e = c.spec.objects[0];
  for (std::size_t i = 0; i < m.n_vertices(); ++i) {
    const double d = signed_distance(e, m.position(i));
    out.mean_abs += std::abs(d);
    out.signed_mean += d;
    out.max_travel = std::max(out.max_travel, norm(m.position(i) - initial.position(i)));
    const Vec3 a = e.semi_axes;
    const Vec3 q = mul_transposed(e.rotation, m.position(i) - e.centre);
    const Vec3 n_local = normalized(Vec3{q.x / (a.x * a.x), q.y / (a.y * a.y), q.z / (a.z * a.z)});
    const double nk = std::abs(mul_transposed(v.direction(), mul(e.rotation, n_local)).z);
    const int zone = nk < 1.0 / 3 ? 0 : (nk < 2.0 / 3 ? 1 : 2);
    out.zone_signed[zone] += d;
    ++out.zone_count[zone];
  }
  if (g_worst > 0) {
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t i = 0; i < m.n_vertices(); ++i)
      order.emplace_back(-std::abs(signed_distance(e, m.position(i))), i);
    std::sort(order.begin(), order.end());
    for (int k = 0; k < g_worst && k < static_cast<int>(order.size()); ++k) {
      const Vec3 q = mul_transposed(e.rotation, m.position(order[k].second) - e.centre);
      std::printf("  worst: at (%.2f, %.2f, %.2f) in the object's frame, error %+.4f\n", q.x, q.y,
                  q.z, signed_distance(e, m.position(order[k].second)));
    }
  }
  out.mean_abs /= static_cast<double>(m.n_vertices());
  out.signed_mean /= static_cast<double>(m.n_vertices());
  for (int z = 0; z < 3; ++z)
    if (out.zone_count[z]) out.zone_signed[z] /= out.zone_count[z];
  return out;
}

Case sphere(const std::string& name, double radius, double psf, double bias, double noise) {
  Case c;
  c.name = name;
  c.spec = paper_sphere_spec();
  c.spec.objects[0].semi_axes = {radius, radius, radius};
  c.spec.psf_sigma_mm = psf;
  c.spec.bias_amplitude = bias;
  c.spec.noise_sigma = noise;
  c.mesh.max_deviation_mm = 3;
  c.capture_mm = 3;
  c.true_psf_mm = {psf, psf, psf};
  return c;
}

Case ball(double radius) {
  Case c =
      sphere("ball R " + std::to_string(static_cast<int>(radius)) + ", PSF 1", radius, 1, 0, 0);
  c.spec.size = {48, 48, 48};
  c.spec.objects[0].centre = {23.5, 23.5, 23.5};
  c.mesh.max_deviation_mm = c.capture_mm = std::min(3.0, radius / 2);
  c.mesh.subdivisions = radius < 6 ? 2 : 3;
  return c;
}

Case ellipsoid(const std::string& name, double psf, double bias, double noise) {
  Case c;
  c.name = name;
  c.spec = ellipsoid_on_anisotropic_grid(psf, bias, noise);
  c.mesh.subdivisions = 4;
  c.mesh.max_deviation_mm = c.capture_mm = 4;
  c.true_psf_mm = {psf, psf, psf};
  return c;
}

Case anisotropic_ct_sphere(const Vec3& psf, double noise) {
  Case c;
  char name[96];
  std::snprintf(name, sizeof name, "sphere R 15, 0.6x0.6x2.5, PSF %.1f/%.1f/%.1f, noise %.0f",
                psf.x, psf.y, psf.z, noise);
  c.name = name;
  c.spec = ct_sphere_on_anisotropic_grid(psf, noise, 0);
  c.mesh.subdivisions = 4;
  c.mesh.max_deviation_mm = c.capture_mm = 5;
  c.true_psf_mm = c.spec.psf_sigma_axes_mm;
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ED accuracy on analytic phantoms with the blur estimated, true, or 0"};
  std::string filter;
  app.add_option("--only", filter, "Run only the cases whose name contains this text");
  bool no_bias = false, no_curvature = false;
  int worst = 0;
  bool no_guard = false;
  app.add_flag("--no-crossing-guard", no_guard,
               "Let ED make triangles cross (shows what the guard holds back)");
  app.add_option("--worst", worst, "Print the N vertices of largest error per run");
  app.add_flag("--no-curvature-correction", no_curvature, "Run ED without its curvature shift");
  app.add_flag("--no-bias-correction", no_bias, "Run ED without its bias correction");
  bool no_shape = false;
  app.add_flag("--no-shape-model", no_shape,
               "Run ED with the first-order curvature shift only (no blurred copy of the mesh)");
  app.add_option("--final-sigma", g_final_sigma_voxels,
                 "The final detection scale in voxel lengths (default: the detector's own)");
  CLI11_PARSE(app, argc, argv);
  g_bias_correction = !no_bias;
  g_worst = worst;
  g_crossing_guard = !no_guard;
  g_curvature_correction = !no_curvature;
  g_shape_model = !no_shape;

  std::vector<Case> cases = {
      sphere("sphere R 12.5, PSF 1, bias 20 %, noise 5", 12.5, 1, 0.2, 5),
      sphere("sphere R 12.5, clean", 12.5, 0, 0, 0),
      ball(12),
      ball(8),
      ball(5),
      ball(3),
      sphere("sphere R 14, PSF 0.5, noise 5", 14, 0.5, 0, 5),
      sphere("sphere R 14, PSF 1, noise 5", 14, 1, 0, 5),
      sphere("sphere R 14, PSF 1.5, noise 5", 14, 1.5, 0, 5),
      sphere("sphere R 14, PSF 2, noise 5", 14, 2, 0, 5),
      ellipsoid("ellipsoid 30x20x12 on 0.8x0.8x2, clean", 0, 0, 0),
      ellipsoid("ellipsoid 30x20x12 on 0.8x0.8x2, PSF 1.2, bias 15 %, noise 5", 1.2, 0.15, 5),
      anisotropic_ct_sphere({0.6, 0.6, 1.4}, 20),
      anisotropic_ct_sphere({0, 0, 0}, 0),
      anisotropic_ct_sphere({0.6, 0.6, 0}, 0),
      anisotropic_ct_sphere({0, 0, 1.4}, 0),
      anisotropic_ct_sphere({0.6, 0.6, 1.4}, 0),
  };
  std::printf("%-62s %-5s %9s %9s %7s %5s %5s  %-23s  %s\n", "case (errors in mm; travel / D)",
              "psf", "mean|d|", "signed", "travel", "held", "cross", "signed: equator mid pole",
              "PSF used (mm, grid axes i j k)");
  for (const Case& c : cases) {
    if (!filter.empty() && c.name.find(filter) == std::string::npos) continue;
    const Volume v = render_phantom(c.spec);
    const Mesh initial = initial_mesh(c.spec.objects[0], c.mesh);
    for (const char* mode : {"auto", "true", "0"}) {
      const Outcome o = run(c, v, initial, mode);
      std::printf("%-62s %-5s %9.4f %+9.4f %7.3f %5d %5d  %+.4f %+.4f %+.4f  %.3f %.3f %.3f%s%s\n",
                  c.name.c_str(), mode, o.mean_abs, o.signed_mean, o.max_travel / c.capture_mm,
                  o.held_back, o.crossing_pairs, o.zone_signed[0], o.zone_signed[1],
                  o.zone_signed[2], o.psf.x, o.psf.y, o.psf.z,
                  o.used ? (" (" + std::to_string(o.used) + " points)").c_str() : "",
                  o.warning.empty() ? "" : (" warning: " + o.warning).c_str());
      std::fflush(stdout);
    }
  }
  return 0;
}
