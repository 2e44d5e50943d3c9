// The thin-wall fit (wall_fit.h, wall_probe.h): the model and its fit on exact 1-D profiles of
// blurred spherical shells, the run-wide wall density, and ED on CT-like shell phantoms
// (issue 12), in voxel units.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>

#include "refine/mesh/mesh_io.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/wall_fit.h"
#include "refine/phantom/phantom.h"
#include "refine/phantom/shell.h"
#include "refine/phantom/torus.h"
#include "test_support.h"

using namespace refine;

namespace {

// A ball of radius r0 blurred by a Gaussian of SD s, at distance r from its centre (exact).
double blurred_ball(double r, double r0, double s) {
  const double k = std::sqrt(2.0) * s;
  return 0.5 * (std::erf((r0 - r) / k) + std::erf((r0 + r) / k)) -
         s / (r * std::sqrt(2 * M_PI)) *
             (std::exp(-(r - r0) * (r - r0) / (2 * s * s)) -
              std::exp(-(r + r0) * (r + r0) / (2 * s * s)));
}

struct ShellProfile {
  double outer = 20, wall = 3, blur = 1.2;
  double outside = 0, bone = 1000, cavity = 300;
  // Seen from the outer surface (own edge at r = outer) or from the inner one.
  bool from_inside = false;
  double value_at(double r) const {
    return outside + (bone - outside) * blurred_ball(r, outer, blur) +
           (cavity - bone) * blurred_ball(r, outer - wall, blur);
  }
  // The profile the probe would record, starts off the truth by `start_error` (the pushed
  // maxima lie outside the wall), samples every half voxel.
  WallProfile profile(double start_error, double noise = 0, std::mt19937* rng = nullptr) const {
    WallProfile p;
    const double own = from_inside ? outer - wall : outer;
    // t runs along the direction in which the own edge falls: outwards from the outer edge,
    // inwards (into the cavity) from the inner one.
    const double sign = from_inside ? -1 : 1;
    p.blur_mm = blur;
    p.curvature_per_mm = sign / own;
    p.own_start_mm = start_error;
    p.far_start_mm = -wall - start_error;
    p.noise_sd = noise;
    std::normal_distribution<double> gauss(0, noise);
    const double margin = 3 * blur + 1;
    for (double t = p.far_start_mm - margin; t <= p.own_start_mm + margin; t += 0.5) {
      p.t.push_back(t);
      p.value.push_back(value_at(own + sign * t) + (rng ? gauss(*rng) : 0.0));
    }
    return p;
  }
};

}  // namespace

// Curved blurred-slab model against exact blurred shells: both edges within 0.006 voxel for
// walls of 1.5-4 voxels at radius 20 and 0.015 at radius 8 (the model's first-order curvature
// term), seen from either side; without the curvature term the fit is off by about s^2 H. A wall
// as thick as half its radius of curvature is no thin wall.
TEST(WallFit, RecoversBothEdgesOfExactBlurredShells) {
  for (double outer : {20.0, 8.0})
    for (double wall : {1.5, 2.0, 3.0, 4.0})
      for (bool inside : {false, true}) {
        ShellProfile shell;
        shell.outer = outer;
        shell.wall = wall;
        shell.from_inside = inside;
        const WallProfile p = shell.profile(0.3);
        const WallFit f = fit_wall(p, shell.bone);
        if (!inside && wall / outer >= 0.5) {  // 1 - w H2 <= 0.5
          EXPECT_FALSE(f.accepted) << outer << " " << wall << " " << inside;
          continue;
        }
        ASSERT_TRUE(f.converged);
        EXPECT_TRUE(f.accepted) << outer << " " << wall << " " << inside;
        const double tol = outer >= 20 ? 0.006 : 0.015;
        EXPECT_NEAR(f.model.e2, 0, tol) << outer << " " << wall << " " << inside;
        EXPECT_NEAR(f.model.e1, -wall, tol) << outer << " " << wall << " " << inside;
        // (a small cavity has no plateau: B is only a level there)
        if (outer >= 20) {
          EXPECT_NEAR(f.model.b, inside ? shell.cavity : shell.outside, 2);
        }
        if (outer == 8.0 && wall == 3.0) {
          WallProfile flat = p;
          flat.curvature_per_mm = 0;
          const WallFit g = fit_wall(flat, shell.bone);
          EXPECT_GT(std::abs(g.model.e2), 0.05) << "the curvature term no longer matters";
        }
      }
}

// Starting guesses a voxel off in either direction reach the same fit.
TEST(WallFit, RobustToTheStartingGuesses) {
  ShellProfile shell;
  const WallProfile wide = shell.profile(1.0);
  auto started = [&](double err) {
    WallProfile p = wide;
    p.own_start_mm = err;
    p.far_start_mm = -shell.wall - err;
    return fit_wall(p, shell.bone);
  };
  const WallFit ref = started(0.2);
  ASSERT_TRUE(ref.accepted);
  for (double err : {-0.7, 0.0, 1.0}) {
    const WallFit f = started(err);
    ASSERT_TRUE(f.converged) << err;
    EXPECT_NEAR(f.model.e2, ref.model.e2, 1e-4) << err;
    EXPECT_NEAR(f.model.e1, ref.model.e1, 1e-4) << err;
  }
}

// Noise 20 on the raw voxels is about 5 on the 0.7-voxel pre-blurred samples: the fit is
// unbiased to 0.01 voxel with a per-vertex SD of a few hundredths.
TEST(WallFit, UnbiasedUnderNoise) {
  std::mt19937 rng(5);
  for (double wall : {2.0, 3.0}) {
    ShellProfile shell;
    shell.wall = wall;
    shell.blur = wall == 2.0 ? std::sqrt(1 + 1.0 / 12 + 0.49) : std::sqrt(0.64 + 1.0 / 12 + 0.49);
    double sum_e2 = 0, sum_w = 0, sum_e2_2 = 0;
    int n = 0;
    for (int i = 0; i < 400; ++i) {
      const WallFit f = fit_wall(shell.profile(0.3, 5.0, &rng), shell.bone);
      if (!f.accepted) continue;
      ++n;
      sum_e2 += f.model.e2;
      sum_e2_2 += f.model.e2 * f.model.e2;
      sum_w += f.thickness_mm() - wall;
    }
    ASSERT_GT(n, 380) << "the guards refuse good fits";
    const double mean = sum_e2 / n, sd = std::sqrt(sum_e2_2 / n - mean * mean);
    std::printf("wall %.0f: edge bias %.4f SD %.4f, thickness bias %.4f voxel (%d fits)\n", wall,
                mean, sd, sum_w / n, n);
    EXPECT_LT(std::abs(mean), 0.01);
    EXPECT_LT(std::abs(sum_w / n), 0.01);
    EXPECT_LT(sd, 0.08);
  }
}

// The guards: a cavity brighter than the fitted wall is no wall of the bright object, and a
// fit whose edges leave the window is refused.
TEST(WallFit, GuardsRefuseWhatIsNotAWall) {
  ShellProfile shell;
  EXPECT_TRUE(fit_wall(shell.profile(0.3), shell.bone).accepted);
  EXPECT_FALSE(fit_wall(shell.profile(0.3), 0.2 * shell.bone).accepted);  // C below the cavity
  WallProfile cut = shell.profile(0.3);
  cut.t.resize(cut.t.size() - 6);  // the window ends less than 1.5 blurs past the own edge
  cut.value.resize(cut.t.size());
  EXPECT_FALSE(fit_wall(cut, shell.bone).accepted);
}

// One density for all walls: from noisy profiles of walls 2-4 voxels, within 1 %.
TEST(WallFit, WallDensityFromAllProfiles) {
  std::mt19937 rng(11);
  std::vector<std::shared_ptr<const WallProfile>> profiles;
  for (int i = 0; i < 200; ++i) {
    ShellProfile shell;
    shell.wall = 2 + 2.0 * (i % 10) / 9;
    shell.from_inside = i % 2;
    profiles.push_back(std::make_shared<WallProfile>(shell.profile(0.3, 5.0, &rng)));
  }
  profiles.push_back(nullptr);  // vertices without a wall are skipped
  const auto c = estimate_wall_density(profiles, 2);
  ASSERT_TRUE(c.has_value());
  std::printf("wall density %.2f (truth 1000) from %d profiles\n", c->density, c->profiles_used);
  EXPECT_NEAR(c->density, 1000, 10);
  EXPECT_EQ(c->profiles_used, 200);
  profiles.resize(10);
  EXPECT_FALSE(estimate_wall_density(profiles, 2).has_value()) << "10 profiles are too few";
}

namespace {

struct WallCase {
  double wall, psf;
};

struct WallResult {
  double outer_signed = 0, inner_signed = 0, outer_abs = 0, inner_abs = 0;
  double median_thickness = 0, max_travel = 0;
  double thin_wall_fraction = 0;
  double density = 0;
  double estimated_psf = 0;  // with the blur read from the image (the inner surface's run)
  bool blur_from_walls = false;
};

// ED alone on a CT shell (outside 0, wall 1000, cavity 300, noise 20, outer radius 20), from
// poor initial meshes of both surfaces with D = half the wall, --psf at its true value.
WallResult run_shell(const WallCase& c, bool fit_walls, bool blur_automatic = false) {
  CtShell shell;
  shell.centre = {27.5, 27.5, 27.5};
  shell.wall = c.wall;
  PhantomSpec spec;
  spec.size = {56, 56, 56};
  spec.psf_sigma_mm = c.psf;
  spec.noise_sigma = 20;
  shell.add_to(spec);
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.max_deviation_mm = c.wall / 2;
  EdgeDetectorParams p;
  p.max_distance_mm = c.wall / 2;
  p.psf = {blur_automatic, {c.psf, c.psf, c.psf}};
  p.fit_thin_walls = fit_walls;
  p.prevent_crossings = false;  // localisation alone (the guard is tested in test_edge_detector)
  ScaleSpaceEdgeDetector ed(v, p);
  WallResult r;
  std::vector<double> thickness;
  int walls = 0, vertices = 0;
  for (bool inner : {false, true}) {
    const Mesh start = inner ? cavity_initial_mesh(shell, ms) : initial_mesh(shell.outer(), ms);
    Mesh m = start;
    if (blur_automatic) {
      const BlurEstimate& b = ed.estimate_blur(start);
      r.estimated_psf = b.psf_sigma_mm.x;
      r.blur_from_walls = b.from_walls;
    }
    const EdgeDetectorStats s = ed.apply(m);
    const std::vector<double> w = m.wall_thickness_per_vertex();
    walls += s.status.thin_wall;
    vertices += s.vertices;
    if (inner) r.density = s.wall_density;
    double sum = 0, sum_abs = 0;
    for (std::size_t i = 0; i < m.n_vertices(); ++i) {
      const double e = inner ? shell.inner_error(m.position(i)) : shell.outer_error(m.position(i));
      sum += e;
      sum_abs += std::abs(e);
      r.max_travel = std::max(r.max_travel, norm(m.position(i) - start.position(i)));
      if (std::isfinite(w[i])) thickness.push_back(w[i]);
    }
    const double n = static_cast<double>(m.n_vertices());
    (inner ? r.inner_signed : r.outer_signed) = sum / n;
    (inner ? r.inner_abs : r.outer_abs) = sum_abs / n;
  }
  r.thin_wall_fraction = static_cast<double>(walls) / vertices;
  if (!thickness.empty()) {
    std::nth_element(thickness.begin(), thickness.begin() + thickness.size() / 2, thickness.end());
    r.median_thickness = thickness[thickness.size() / 2];
  }
  return r;
}

}  // namespace

// Issue 12 asked per wall |signed| <= 0.03 voxel (3 voxels, PSF 0.8) and <= 0.05 (2 voxels,
// PSF 1) and the thickness map's median within 0.15 mm; the bounds are now 1.5x what is
// reached. No vertex beyond D.
TEST(WallFit, CtShellsEdAlone) {
  for (const WallCase c : {WallCase{3.0, 0.8}, WallCase{2.0, 1.0}}) {
    const WallResult before = run_shell(c, false);
    const WallResult r = run_shell(c, true);
    std::printf(
        "wall %.0f PSF %.1f: outer signed %+.4f (ED alone %+.4f) mean |d| %.4f, inner signed "
        "%+.4f (%+.4f) mean |d| %.4f, thickness median %.4f, %.0f %% fitted, density %.1f, max "
        "travel %.3f (D %.1f)\n",
        c.wall, c.psf, r.outer_signed, before.outer_signed, r.outer_abs, r.inner_signed,
        before.inner_signed, r.inner_abs, r.median_thickness, 100 * r.thin_wall_fraction, r.density,
        r.max_travel, c.wall / 2);
    // Measured (seeded noise), wall 3 / 2: signed +0.0004 / +0.0036 outer, +0.0005 / +0.0045
    // inner; mean |d| 0.0143 / 0.0181 outer, 0.0203 / 0.0277 inner; thickness 3.0025 /
    // 2.0133. The bounds were set at 1.5x the figures before the phantoms blurred ahead of
    // their voxels (+0.0003 / +0.0036, -0.0004 / +0.0035; 3.0021 / 2.0124): now 1.2-1.5x (the
    // thicknesses 1.28x and 1.43x), and for the signed means near 0 of wall 3 a tenth of their
    // mean |d|.
    const bool thick = c.wall >= 3;
    EXPECT_LE(std::abs(r.outer_signed), thick ? 0.002 : 0.0055);
    EXPECT_LE(std::abs(r.inner_signed), thick ? 0.002 : 0.0055);
    EXPECT_LE(r.outer_abs, thick ? 0.022 : 0.028);
    EXPECT_LE(r.inner_abs, thick ? 0.031 : 0.042);
    EXPECT_NEAR(r.median_thickness, c.wall, thick ? 0.0032 : 0.019);
    EXPECT_LE(r.max_travel, c.wall / 2 + 1e-9);
    EXPECT_GT(r.thin_wall_fraction, 0.8);
  }
}

// Solid objects are not walls: no vertex of the paper's sphere (clean and noisy), of balls of
// radius 3-12 voxels with PSF 1, or of the torus has a second edge flagged behind it.
TEST(WallFit, SolidObjectsAreNotFlagged) {
  auto candidates = [](const PhantomSpec& spec, const Mesh& start, double psf) {
    const Volume v = render_phantom(spec);
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    p.psf = {false, {psf, psf, psf}};
    p.prevent_crossings = false;
    Mesh m = start;
    const EdgeDetectorStats s = ScaleSpaceEdgeDetector(v, p).apply(m);
    EXPECT_EQ(s.status.thin_wall, 0);
    return s.wall_candidates;
  };
  PhantomSpec sphere = paper_sphere_spec();
  EXPECT_EQ(candidates(sphere, initial_mesh(sphere.objects[0], InitialMeshSpec{}), 0), 0);
  sphere.noise_sigma = 10;
  EXPECT_EQ(candidates(sphere, initial_mesh(sphere.objects[0], InitialMeshSpec{}), 0), 0);
  for (double radius : {3.0, 5.0, 8.0, 12.0}) {
    PhantomSpec ball = paper_sphere_spec();
    ball.size = {40, 40, 40};
    ball.objects[0].centre = {19.5, 19.5, 19.5};
    ball.objects[0].semi_axes = {radius, radius, radius};
    ball.psf_sigma_mm = 1;
    InitialMeshSpec ms;
    ms.max_deviation_mm = std::min(3.0, radius / 2);
    EXPECT_EQ(candidates(ball, initial_mesh(ball.objects[0], ms), 1), 0) << "radius " << radius;
  }
  PhantomSpec torus;
  torus.size = {80, 80, 50};
  Torus t;
  t.centre = {39.5, 39.5, 24.5};
  t.major_radius = 20;
  t.minor_radius = 7;
  torus.tori.push_back(t);
  torus.psf_sigma_mm = 1;
  torus.noise_sigma = 5;
  EXPECT_EQ(candidates(torus, initial_mesh(t, InitialMeshSpec{}), 1), 0);
}

namespace {

// What VTK's own readers see of the thickness array in `path` (tests/vtk_read_back.py):
// {NaN count, median of the rest}, or {-1, NaN} when the array is missing.
std::pair<int, double> vtk_sees_thickness(const std::string& path) {
  const std::string seen =
      refine::testing::run_command("/usr/bin/python3 " + std::string(TESTS_DIR) +
                                   "/vtk_read_back.py " + path)
          .output;
  const auto at = seen.find("\"wall_thickness_mm\": {\"nan\": ");
  if (at == std::string::npos) return {-1, NAN};
  int nan_count = -1;
  double median = NAN;
  std::sscanf(seen.c_str() + at, "\"wall_thickness_mm\": {\"nan\": %d, \"median\": %lf", &nan_count,
              &median);
  return {nan_count, median};
}

}  // namespace

// The thickness map in the outputs and the wall density in the report: .vtk (binary where NaN is
// present: VTK's ASCII reader cannot read it), .vtp and .ply, read back by VTK and (.vtk, .ply) by
// refine-mesh itself, after ED alone and after the whole protocol; left out where no wall was
// fitted (a solid sphere).
TEST(WallFit, ThicknessMapIsWrittenAndReadsBack) {
  using refine::testing::run_make_phantom;
  using refine::testing::run_refine_mesh;
  const std::string dir = refine::testing::scratch_dir("wall_map");
  ASSERT_EQ(run_make_phantom("-o " + dir +
                             "/shell.nrrd --shape shell --size 56 56 56 --wall 3 "
                             "--contrast 1000 --cavity 300 --psf 0.8 --noise 20 --max-deviation "
                             "1.5 --mesh " +
                             dir + "/outer.off --inner-mesh " + dir + "/inner.off")
                .exit_code,
            0);
  const std::string common =
      dir + "/shell.nrrd " + dir + "/outer.off --max-distance 1.5 --psf 0.8 ";
  for (const char* ext : {".vtk", ".vtp", ".ply"}) {
    const std::string out = dir + "/ed" + ext;
    const auto r = run_refine_mesh(common + "--steps ED -o " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("wall density"), std::string::npos) << r.output;
    if (std::string(ext) != ".vtp") {  // not an input format
      EXPECT_NO_THROW(read_mesh(out)) << ext;
    }
    if (std::string(ext) == ".ply") {
      EXPECT_NE(refine::testing::read_text(out).find("property float wall_thickness_mm"),
                std::string::npos);
      continue;
    }
    const auto [nan_count, median] = vtk_sees_thickness(out);
    EXPECT_GE(nan_count, 0) << "VTK does not see the array in " << out;
    EXPECT_LT(nan_count, 642 / 10) << ext;
    EXPECT_NEAR(median, 3.0, 0.15) << ext;
  }
  // The full protocol (ES and smoothing after the first ED): the map of the last ED.
  const auto r = run_refine_mesh(common + "--quality 0.8 -o " + dir + "/protocol.vtp --report " +
                                 dir + "/report.json --qc " + dir + "/qc");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The QC page shows the thickness map's histogram, not "not measured".
  const std::string page = refine::testing::read_text(dir + "/qc/index.html");
  EXPECT_EQ(page.find("Wall thickness: not measured"), std::string::npos);
  EXPECT_NE(page.find("wall thickness per vertex"), std::string::npos);
  // The report carries each ED's wall count and density (the truth is 1000).
  const std::string report = refine::testing::read_text(dir + "/report.json");
  const auto at = report.find("\"wall_density\": ");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NEAR(std::atof(report.c_str() + at + 16), 1000, 20);
  EXPECT_NE(report.find("\"thin_wall\": "), std::string::npos);
  const auto [nan_count, median] = vtk_sees_thickness(dir + "/protocol.vtp");
  EXPECT_GE(nan_count, 0);
  EXPECT_LT(nan_count, 642 / 10);
  EXPECT_NEAR(median, 3.0, 0.15);
  // A solid sphere has no wall: no array, and the .vtk stays ASCII.
  ASSERT_EQ(run_make_phantom("-o " + dir + "/sphere.nrrd --mesh " + dir + "/sphere.off").exit_code,
            0);
  ASSERT_EQ(run_refine_mesh(dir + "/sphere.nrrd " + dir + "/sphere.off --steps ED -o " + dir +
                            "/sphere.vtk")
                .exit_code,
            0);
  EXPECT_EQ(vtk_sees_thickness(dir + "/sphere.vtk").first, -1);
  EXPECT_NE(refine::testing::read_text(dir + "/sphere.vtk").find("\nASCII\n"), std::string::npos);
}

// The wall density is one sum over all profiles in a fixed order, and each fit is the
// vertex's own: the result does not depend on the thread count.
TEST(WallFit, IndependentOfTheThreadCount) {
  CtShell shell;
  shell.centre = {27.5, 27.5, 27.5};
  PhantomSpec spec;
  spec.size = {56, 56, 56};
  spec.psf_sigma_mm = 0.8;
  spec.noise_sigma = 20;
  shell.add_to(spec);
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.max_deviation_mm = 1.5;
  std::vector<Mesh> meshes;
  std::vector<std::vector<double>> thickness;
  std::vector<double> density;
  for (int threads : {1, 2, 3}) {
    EdgeDetectorParams p;
    p.max_distance_mm = 1.5;
    p.psf = parse_point_spread("0.8");
    p.threads = threads;
    Mesh m = initial_mesh(shell.outer(), ms);
    density.push_back(ScaleSpaceEdgeDetector(v, p).apply(m).wall_density);
    thickness.push_back(m.wall_thickness_per_vertex());
    meshes.push_back(m);
  }
  for (std::size_t k = 1; k < meshes.size(); ++k) {
    EXPECT_EQ(density[k], density[0]);
    for (std::size_t i = 0; i < meshes[0].n_vertices(); ++i) {
      ASSERT_EQ(meshes[k].position(i).x, meshes[0].position(i).x);
      ASSERT_EQ(meshes[k].position(i).y, meshes[0].position(i).y);
      ASSERT_EQ(meshes[k].position(i).z, meshes[0].position(i).z);
      ASSERT_EQ(std::isnan(thickness[k][i]), std::isnan(thickness[0][i]));
      if (!std::isnan(thickness[0][i])) {
        ASSERT_EQ(thickness[k][i], thickness[0][i]);
      }
    }
  }
}

// The same without --psf: no isolated edge qualifies for the blur estimate (every vertex has
// the wall's far edge behind it), so the blur is read from the walls themselves.
TEST(WallFit, CtShellsWithTheBlurReadFromTheWalls) {
  for (const WallCase c : {WallCase{3.0, 0.8}, WallCase{2.0, 1.0}}) {
    const WallResult r = run_shell(c, true, true);
    std::printf(
        "wall %.0f PSF %.1f, estimated %.3f%s: outer signed %+.4f, inner %+.4f, thickness "
        "median %.4f, density %.1f\n",
        c.wall, c.psf, r.estimated_psf, r.blur_from_walls ? " from the walls" : "", r.outer_signed,
        r.inner_signed, r.median_thickness, r.density);
    EXPECT_TRUE(r.blur_from_walls);
    EXPECT_NEAR(r.estimated_psf, c.psf, 0.15);
    // Measured, wall 3 / 2: signed -0.0002 / +0.0268 outer, -0.0005 / +0.0388 inner,
    // thickness 3.0010 / 2.0710 (before the phantoms blurred ahead of their voxels: +0.0015 /
    // +0.0016 and 3.0054 for wall 3); the bounds 1.5x the earlier figures (wall 2's signed:
    // the 0.05, tighter).
    const bool thick = c.wall >= 3;
    EXPECT_LE(std::abs(r.outer_signed), thick ? 0.0025 : 0.05);
    EXPECT_LE(std::abs(r.inner_signed), thick ? 0.0025 : 0.05);
    EXPECT_NEAR(r.median_thickness, c.wall, thick ? 0.0081 : 0.11);
    EXPECT_LE(r.max_travel, c.wall / 2 + 1e-9);
  }
}
