// ED accuracy on analytic phantoms: the figures of issue 3, in voxel units.
#include <gtest/gtest.h>

#include <cmath>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;
using refine::testing::vertex_error;

namespace {

struct Case {
  PhantomSpec spec = paper_sphere_spec();
  InitialMeshSpec mesh;
  EdgeDetectorParams ed;
};

refine::testing::SurfaceError run_ed(const Case& c, Mesh* out = nullptr) {
  const Volume v = render_phantom(c.spec);
  Mesh m = initial_mesh(c.spec.objects[0], c.mesh);
  EdgeDetectorParams p = c.ed;
  if (p.max_distance_mm == 0) p.max_distance_mm = c.mesh.max_deviation_mm;
  ScaleSpaceEdgeDetector ed(v, p);
  ed.apply(m);
  if (out) *out = m;
  return vertex_error(m, c.spec.objects[0]);
}

}  // namespace

TEST(EdgeDetector, ScalesAreLogarithmicFromDToOneVoxel) {
  const Volume v = render_phantom(paper_sphere_spec());
  EdgeDetectorParams p;
  p.mode = EdgeMode::Paper;
  p.max_distance_mm = 3;
  ScaleSpaceEdgeDetector ed(v, p);
  const auto s = ed.scales_mm(3);
  ASSERT_GE(s.size(), 5u);
  EXPECT_NEAR(s.back(), 1.0, 1e-12);
  EXPECT_LE(s.front(), 3.0 + 1e-12);
  EXPECT_GT(s.front(), 3.0 / std::pow(2.0, 1.0 / 3));
  for (std::size_t i = 1; i < s.size(); ++i)
    EXPECT_NEAR(s[i - 1] / s[i], std::pow(2.0, 1.0 / 3), 1e-9);
}

TEST(EdgeDetector, PaperModeMeanRadiusWithinQuarterVoxel) {
  Case c;
  c.ed.mode = EdgeMode::Paper;
  const auto e = run_ed(c);
  std::printf("paper mode: mean |d| %.4f max %.4f signed %.4f voxel\n", e.mean_abs, e.max_abs,
              e.signed_mean);
  // The paper's claim is 0.25 voxel. Measured mean 0.1218, signed -0.0347, max 0.3717; 1.5x.
  EXPECT_LT(e.mean_abs, 0.183);
  EXPECT_LT(std::abs(e.signed_mean), 0.052);
  EXPECT_LT(e.max_abs, 0.56);
}

TEST(EdgeDetector, AccurateModeCleanSphere) {
  Case c;
  const auto e = run_ed(c);
  RecordProperty("mean_abs", std::to_string(e.mean_abs));
  std::printf("clean sphere: mean |d| %.4f max %.4f signed %.4f voxel\n", e.mean_abs, e.max_abs,
              e.signed_mean);
  // Measured 0.0017 mean (the README's figure), 0.0198 max; 1.5x, rounded up.
  EXPECT_LE(e.mean_abs, 0.0026);
  EXPECT_LE(e.max_abs, 0.03);
}

TEST(EdgeDetector, AccurateModeNoisySphere) {
  Case c;
  c.spec.noise_sigma = 10;
  const auto e = run_ed(c);
  std::printf("noise 10: mean |d| %.4f max %.4f signed %.4f voxel\n", e.mean_abs, e.max_abs,
              e.signed_mean);
  EXPECT_LE(e.mean_abs, 0.04);  // measured 0.0267 (seeded noise); 1.5x
}

TEST(EdgeDetector, AccurateModeBlurBiasNoise) {
  Case c;
  c.spec.psf_sigma_mm = 1;
  c.spec.bias_amplitude = 0.2;
  c.spec.noise_sigma = 5;
  c.ed.psf = parse_point_spread("1");
  const auto e = run_ed(c);
  std::printf("psf 1 bias 20%% noise 5: mean |d| %.4f max %.4f signed %.4f voxel\n", e.mean_abs,
              e.max_abs, e.signed_mean);
  // Measured 0.0201 mean, -0.0050 signed; 1.5x and 1.4x.
  EXPECT_LE(e.mean_abs, 0.03);
  EXPECT_LE(std::abs(e.signed_mean), 0.007);
}

class SmallSpheres : public ::testing::TestWithParam<double> {};

TEST_P(SmallSpheres, SignedBiasWithPsf) {
  const double r = GetParam();
  Case c;
  c.spec.size = {48, 48, 48};
  c.spec.objects[0].centre = {23.5, 23.5, 23.5};
  c.spec.objects[0].semi_axes = {r, r, r};
  c.spec.psf_sigma_mm = 1;
  c.ed.psf = parse_point_spread("1");
  c.mesh.max_deviation_mm = std::min(3.0, r / 2);
  c.mesh.subdivisions = r < 6 ? 2 : 3;
  const auto e = run_ed(c);
  std::printf("R %.0f psf 1: mean |d| %.4f signed %.4f voxel\n", r, e.mean_abs, e.signed_mean);
  // The issue asks 0.02 for R >= 5. Measured on phantoms whose PSF blurs the object before the
  // voxels integrate it (phantom.h): -0.0109 (R 3, the small-object fallback), +0.0005,
  // +0.0002, +0.0005 (R 5, 8, 12); with the PSF applied to the voxels afterwards they read
  // -0.0045, +0.0019, +0.0015, +0.0024. About 1.2x and 3x.
  EXPECT_LE(std::abs(e.signed_mean), r < 4 ? 0.013 : 0.0015);
}
INSTANTIATE_TEST_SUITE_P(Radii, SmallSpheres, ::testing::Values(3.0, 5.0, 8.0, 12.0));

TEST(EdgeDetector, AnisotropicEllipsoidWithOriginAndRotation) {
  Case c;
  c.spec.size = {80, 80, 40};
  c.spec.spacing = {0.8, 0.8, 2.0};
  c.spec.origin = {-31.7, 12.25, 100.5};
  const double co = std::cos(0.5), si = std::sin(0.5);
  c.spec.direction = Mat3{{{co, -si, 0}, {si, co, 0}, {0, 0, 1}}};
  Ellipsoid e;
  const Volume grid(c.spec.size, c.spec.spacing, c.spec.origin, c.spec.direction);
  e.centre = grid.index_to_world({39.5, 39.5, 19.5});
  e.semi_axes = {18, 13, 24};
  c.spec.objects = {e};
  c.mesh.max_deviation_mm = 4;
  const auto err = run_ed(c);
  std::printf("ellipsoid 0.8x0.8x2: mean |d| %.4f mm max %.4f signed %.4f\n", err.mean_abs,
              err.max_abs, err.signed_mean);
  EXPECT_LE(err.mean_abs, 0.019);  // measured 0.0126 mm; 1.5x
}

TEST(EdgeDetector, DarkInsidePolarity) {
  Case c;
  c.spec.background = 100;
  c.spec.objects[0].intensity = -100;
  const auto e = run_ed(c);
  std::printf("dark inside: mean |d| %.4f max %.4f voxel\n", e.mean_abs, e.max_abs);
  // Measured 0.0017 mean, 0.0198 max, as the bright sphere; 1.5x.
  EXPECT_LE(e.mean_abs, 0.0026);
  EXPECT_LE(e.max_abs, 0.03);
}

TEST(EdgeDetector, FlatVolumeLeavesVerticesInPlace) {
  Case c;
  c.spec.objects[0].intensity = 0;  // nothing to find
  const Volume v = render_phantom(c.spec);
  const Mesh before = initial_mesh(paper_sphere_spec().objects[0], c.mesh);
  Mesh m = before;
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  const auto stats = ScaleSpaceEdgeDetector(v, p).apply(m);
  EXPECT_EQ(stats.status.flat, static_cast<int>(m.n_vertices()));
  EXPECT_EQ(stats.max_move_mm, 0.0);
}

namespace {

// A bright spherical wall of thickness `wall` (outer radius 20) between dark regions.
struct Shell {
  PhantomSpec spec;
  Ellipsoid outer, inner;
  explicit Shell(double wall) {
    outer.centre = inner.centre = {49.5, 49.5, 49.5};
    outer.semi_axes = {20, 20, 20};
    inner.semi_axes = {20 - wall, 20 - wall, 20 - wall};
    outer.intensity = 100;
    inner.intensity = -100;  // intensities add: 0 inside the inner sphere
    spec.objects = {outer, inner};
  }
};

}  // namespace

// Two edges in the region of capture: the detector takes only edges of the object's
// polarity, so the wall's inner side never captures a vertex; a wall thin enough for its
// edges to push each other apart is localised again at one voxel length.
TEST(EdgeDetector, ThinWallFollowsTheOuterEdge) {
  for (double wall : {3.0, 6.0}) {
    const Shell shell(wall);
    const Volume v = render_phantom(shell.spec);
    Mesh m = initial_mesh(shell.outer, InitialMeshSpec{});
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    // Localisation alone: the poor initial mesh has folded triangles, which cross their
    // neighbours once all vertices are on the sphere; the guard (tested below) would hold
    // those back until ES has untangled them.
    p.prevent_crossings = false;
    ScaleSpaceEdgeDetector ed(v, p);
    ed.apply(m);
    const auto e = vertex_error(m, shell.outer);
    std::printf("wall %.0f voxels: outer-surface mean |d| %.4f max %.4f signed %.4f voxel\n", wall,
                e.mean_abs, e.max_abs, e.signed_mean);
    for (const auto& x : m.positions())  // no vertex on the inner edge, none between
      ASSERT_GT(norm(x - shell.outer.centre), 20 - 0.5) << "wall " << wall;
    // A 3-voxel wall is re-localised at one voxel length, where the push is small. Measured
    // mean 0.0079 / 0.0032, max 0.0665 / 0.0220 (3 / 6 voxels); 1.5x.
    EXPECT_LE(e.mean_abs, wall >= 6 ? 0.005 : 0.012);
    EXPECT_LE(e.max_abs, wall >= 6 ? 0.033 : 0.1);
  }
}

// Near the border the kernels read replicated border voxels; points outside the grid are
// left where they are and counted, never moved by extrapolated data.
TEST(EdgeDetector, VerticesNearAndBeyondTheBorder) {
  PhantomSpec spec = paper_sphere_spec();
  // The surface comes within 1.5 voxels of x = 0, where the kernels (4 sigma = 6 voxels)
  // read far past the border; the initial mesh crosses it.
  spec.objects[0].centre = {14.0, 49.5, 49.5};
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.max_deviation_mm = 3;
  Mesh start = initial_mesh(spec.objects[0], ms);
  for (const VertexHandle h : start.vertices()) {  // the side facing the border: 3 voxels out
    Vec3& x = start.point(h);
    if (x.x < 4.5) x.x -= 3;
  }
  Mesh m = start;
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.prevent_crossings = false;  // localisation alone: the vertices left outside stretch triangles
  ScaleSpaceEdgeDetector ed(v, p);
  const auto stats = ed.apply(m);
  int outside_grid = 0, found_near_border = 0;
  double sum = 0;
  for (std::size_t i = 0; i < m.n_vertices(); ++i) {
    const Vec3 idx = v.world_to_index(start.position(i));
    if (!v.contains_index(idx)) {
      ++outside_grid;
      EXPECT_EQ(norm(m.position(i) - start.position(i)), 0.0);  // left in place
      continue;
    }
    const double d = std::abs(norm(m.position(i) - spec.objects[0].centre) - 12.5);
    if (v.world_to_index(m.position(i)).x < 4) {
      ++found_near_border;
      sum += d;
    }
  }
  std::printf("border: %d start outside the grid, %d found within 4 voxels of it, mean |d| %.4f\n",
              outside_grid, found_near_border, sum / std::max(found_near_border, 1));
  EXPECT_GT(outside_grid, 0);
  EXPECT_GE(stats.status.outside, outside_grid);
  ASSERT_GT(found_near_border, 10);
  EXPECT_LE(sum / found_near_border, 0.0036);  // measured 0.0024 (the README's figure); 1.5x
}

// The guard: on the thin wall's poor initial mesh, ED alone makes folded triangles cross
// their neighbours; with the guard those vertices go part of the way and nothing crosses.
TEST(EdgeDetector, HeldBackMovesLeaveNoCrossings) {
  const Shell shell(3.0);
  const Volume v = render_phantom(shell.spec);
  const Mesh start = initial_mesh(shell.outer, InitialMeshSpec{});
  ASSERT_EQ(count_self_intersections(start), 0);
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.prevent_crossings = false;
  Mesh free_moves = start;
  ScaleSpaceEdgeDetector(v, p).apply(free_moves);
  const int crossings_unguarded = count_self_intersections(free_moves);
  ASSERT_GT(crossings_unguarded, 0) << "the phantom no longer exercises the guard";
  p.prevent_crossings = true;
  Mesh guarded = start;
  const auto stats = ScaleSpaceEdgeDetector(v, p).apply(guarded);
  EXPECT_EQ(count_self_intersections(guarded), 0);
  EXPECT_GT(stats.held_back, 0);
  int differ = 0;
  for (std::size_t i = 0; i < start.n_vertices(); ++i) {
    const double to_free = norm(guarded.position(i) - free_moves.position(i));
    differ += to_free > 0;
    // A vertex still held back lies on its own move's segment, short of the end (one the
    // retry released went elsewhere, onto the edge). Not a promise in general: the retry's
    // first round may take a held vertex part of the way to a new edge point, which this shell
    // never does.
    if (!guarded.held_back(VertexHandle(static_cast<int>(i)))) continue;
    const Vec3 move = free_moves.position(i) - start.position(i);
    const Vec3 taken = guarded.position(i) - start.position(i);
    EXPECT_LE(norm(taken), norm(move) + 1e-12);
    EXPECT_LT(norm(cross(taken, move)), 1e-9 * (1 + sqrnorm(move)));
  }
  // Every vertex that ends elsewhere than without the guard was held, then released or not, or
  // gave way for a held neighbour (possibly in both rounds that let neighbours give way).
  EXPECT_GE(differ, stats.held_back + stats.released);
  EXPECT_LE(differ, stats.held_back + stats.released + stats.gave_way);
  std::printf("guard: %d crossings unguarded, 0 guarded, %d of %zu vertices held back\n",
              crossings_unguarded, stats.held_back, start.n_vertices());
  // A few vertices at most: the rest of the mesh reaches the edge.
  EXPECT_LT(stats.held_back, static_cast<int>(start.n_vertices()) / 20);
}

// Issue 15: a vertex that the last ED put on the edge and is now d from that point starts its
// capture at about 2d (at least the final scale), not at D. Vertices pushed 2.8 mm off a sphere
// start at the ladder's 5.04 mm, not D = 8, and come back onto the edge as from D. Told they
// had not moved (their ED position set to where they are), they start at the final scale,
// whose window (+-1.5 mm) holds no maximum: they search again from D and still come back.
// Paper mode always starts from D.
TEST(EdgeDetector, RedetectionStartsAtTheScaleOfTheMotion) {
  const PhantomSpec spec = paper_sphere_spec();
  const Ellipsoid& sphere = spec.objects[0];
  const Volume v = render_phantom(spec);
  EdgeDetectorParams p;
  p.max_distance_mm = 8;
  const ScaleSpaceEdgeDetector ed(v, p);
  ASSERT_LT(ed.scales_mm(5.6).front(), ed.scales_mm(8).front());
  InitialMeshSpec ms;
  ms.max_deviation_mm = 2;
  Mesh placed = initial_mesh(sphere, ms);
  ed.apply(placed);
  const double placed_err = vertex_error(placed, sphere).mean_abs;
  constexpr double kPush = 2.8;
  auto pushed = [&](bool hide_the_motion) {
    Mesh m = placed;
    for (const VertexHandle h : m.vertices()) {
      const Vec3 q = m.position(h.idx());
      m.set_position(h.idx(), q + normalized(q - sphere.centre) * kPush);
      if (hide_the_motion) m.ed_position(h) = m.position(h.idx());
    }
    return m;
  };
  const int n = static_cast<int>(placed.n_vertices());
  Mesh moved = pushed(false);
  EXPECT_GT(ed.apply(moved).motion_scale_starts, n * 9 / 10);
  const auto moved_err = vertex_error(moved, sphere);
  Mesh hidden = pushed(true);
  const EdgeDetectorStats s = ed.apply(hidden);
  const auto hidden_err = vertex_error(hidden, sphere);
  std::printf(
      "placed %.4f; pushed %.1f mm: mean |d| %.4f max %.4f; motion hidden %.4f max %.4f "
      "(%d kept the fine start)\n",
      placed_err, kPush, moved_err.mean_abs, moved_err.max_abs, hidden_err.mean_abs,
      hidden_err.max_abs, s.motion_scale_starts);
  // Measured: placed 0.0018, pushed and back 0.0018 (equal to 1e-4), max 0.0198 both. The
  // 0.0003 lets about ten of the 642 vertices come back at the worst vertex's error.
  EXPECT_LE(moved_err.mean_abs, placed_err + 0.0003);
  EXPECT_LE(moved_err.max_abs, 0.03);
  EXPECT_LT(s.motion_scale_starts, n / 10);  // almost all searched again from D
  EXPECT_LE(hidden_err.max_abs, 0.03);
  p.mode = EdgeMode::Paper;
  Mesh paper = pushed(false);
  EXPECT_EQ(ScaleSpaceEdgeDetector(v, p).apply(paper).motion_scale_starts, 0);
}

// Issue 15: a vertex that moved less than half the final scale since the last ED finds its
// edge without the final window, where the window would have put it; a vertex whose last
// thin-wall probe found no wall is not probed again nearby, one that had a wall always is.
TEST(EdgeDetector, ASmallMoveTracksTheEdgeAndReusesAClearWallProbe) {
  auto run = [](const PhantomSpec& spec, const Ellipsoid& object, const char* name) {
    const Volume v = render_phantom(spec);
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    const ScaleSpaceEdgeDetector ed(v, p);
    Mesh placed = initial_mesh(object, InitialMeshSpec{});
    const EdgeDetectorStats first = ed.apply(placed);
    // 0.3 mm along the surface, less than half the final scale (1.5 mm). Both objects are
    // spheres: the radius is what either search gets right (their lines differ, and with
    // them where along the surface they end, by up to 1e-3 mm).
    Mesh moved = placed;
    for (const VertexHandle h : moved.vertices()) {
      const Vec3 q = moved.position(h.idx());
      const Vec3 n = normalized(q - object.centre);
      const Vec3 t = normalized(cross(n, std::abs(n.z) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0}));
      moved.set_position(h.idx(), q + t * 0.3);
    }
    Mesh fresh = moved;  // the same start, as if no ED had seen it: capture from D
    for (const VertexHandle h : fresh.vertices()) fresh.reset_vertex_state(h);
    // With D at the final scale every ladder is that one scale, but only a vertex that started
    // at the scale of its motion, below D, is known to be next to its edge.
    EdgeDetectorParams at_final = p;
    at_final.max_distance_mm = ed.final_sigma_mm();
    Mesh small_d = moved;
    EXPECT_EQ(ScaleSpaceEdgeDetector(v, at_final).apply(small_d).tracked, 0) << name;
    const EdgeDetectorStats tracked = ed.apply(moved), full = ed.apply(fresh);
    double max_diff = 0;
    for (std::size_t i = 0; i < moved.n_vertices(); ++i)
      max_diff = std::max(max_diff, std::abs(norm(moved.position(i) - object.centre) -
                                             norm(fresh.position(i) - object.centre)));
    std::printf(
        "%s: %d of %d tracked, %d wall probes reused, %d / %d / %d wall candidates, "
        "radii differ by %.2g mm at most\n",
        name, tracked.tracked, tracked.vertices, tracked.wall_probes_reused, first.wall_candidates,
        tracked.wall_candidates, full.wall_candidates, max_diff);
    EXPECT_EQ(full.tracked, 0);
    EXPECT_EQ(full.wall_probes_reused, 0);
    EXPECT_GT(tracked.tracked, tracked.vertices * 9 / 10) << name;
    // Measured: 3.1e-5 mm, and 2.0e-4 at one vertex of the sphere since the bias estimate takes
    // the curved edge's skewed tails out (curved_edge_profile.h; 2.3e-5 on the wall).
    EXPECT_LT(max_diff, 5e-4) << name;
    EXPECT_EQ(tracked.wall_candidates, full.wall_candidates) << name;
    return tracked;
  };
  const PhantomSpec sphere = paper_sphere_spec();
  const EdgeDetectorStats solid = run(sphere, sphere.objects[0], "sphere");
  EXPECT_GT(solid.wall_probes_reused, solid.vertices * 9 / 10);
  const Shell shell(3.0);
  const EdgeDetectorStats walled = run(shell.spec, shell.outer, "3-voxel wall");
  EXPECT_GT(walled.wall_candidates, walled.vertices / 2);
  EXPECT_LT(walled.wall_probes_reused, walled.vertices - walled.wall_candidates + 1);
}

// The walls' density is the scan's: the first ED that can estimate it keeps it, and later EDs
// on the same detector place their vertices against the same value. A fresh detector on the
// moved mesh estimates another density (so the kept one was not re-estimated by chance).
TEST(EdgeDetector, WallDensityIsEstimatedOnceAndKept) {
  const Shell shell(2.0);
  const Volume v = render_phantom(shell.spec);
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.prevent_crossings = false;
  const ScaleSpaceEdgeDetector ed(v, p);
  Mesh m = initial_mesh(shell.outer, InitialMeshSpec{});
  const EdgeDetectorStats first = ed.apply(m);
  ASSERT_TRUE(std::isfinite(first.wall_density)) << first.wall_candidates << " candidates";
  for (const VertexHandle h : m.vertices()) {
    const Vec3 q = m.position(h.idx());
    m.set_position(h.idx(), shell.outer.centre + (q - shell.outer.centre) * 1.02);
  }
  Mesh fresh_mesh = m;
  const EdgeDetectorStats second = ed.apply(m);
  EXPECT_EQ(second.wall_density, first.wall_density);
  const EdgeDetectorStats fresh = ScaleSpaceEdgeDetector(v, p).apply(fresh_mesh);
  ASSERT_TRUE(std::isfinite(fresh.wall_density));
  EXPECT_NE(fresh.wall_density, first.wall_density);
  std::printf("wall density kept %.4f; a fresh estimate on the moved mesh %.4f\n",
              first.wall_density, fresh.wall_density);
}

// Accurate mode's final sigma (1.5 voxel lengths here) is off the 2^(1/3) ladder: it replaces
// the ladder scale less than half a step above it (1.587 mm), whose search gained nothing.
TEST(EdgeDetector, AnOffLadderFinalSigmaReplacesTheScaleJustAboveIt) {
  const Volume v = render_phantom(paper_sphere_spec());
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  ScaleSpaceEdgeDetector ed(v, p);
  ASSERT_NEAR(ed.final_sigma_mm(), 1.5, 1e-12);
  const std::vector<double> s = ed.scales_mm(3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[0], std::pow(2.0, 4.0 / 3), 1e-12);
  EXPECT_NEAR(s[1], 2.0, 1e-12);
  EXPECT_EQ(s[2], 1.5);
  // A ladder of one scale keeps it (its window is the capture's first): 1.587, then 1.5.
  EXPECT_EQ(ed.scales_mm(1.6).size(), 2u);
  // Half a step is the limit: 1.587 stays above a final 1.4 (ratio 1.134 > 2^(1/6) = 1.122) and
  // goes above 1.45 (1.094).
  for (const double final_voxels : {1.4, 1.45}) {
    EdgeDetectorParams q = p;
    q.final_sigma_voxels = final_voxels;
    const std::vector<double> t = ScaleSpaceEdgeDetector(v, q).scales_mm(3);
    ASSERT_FALSE(t.empty());
    EXPECT_EQ(t.back(), final_voxels);
    EXPECT_EQ(t.size(), final_voxels == 1.4 ? 4u : 3u) << "final sigma " << final_voxels;
  }
}
