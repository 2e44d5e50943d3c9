// Resolution control (RM), tangential smoothing (S_T) and the two-target protocol: issue 7.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/edge_collapse.h"
#include "refine/ops/remesh.h"
#include "refine/ops/smoothing.h"
#include "refine/phantom/torus.h"
#include "refine/protocol/protocol.h"
#include "test_support.h"

using namespace refine;
using refine::testing::expect_sound;
using refine::testing::vertex_error;

namespace {

double mesh_area(const Mesh& m) {
  double a = 0;
  for (const auto& t : m.triangles())
    a +=
        0.5 * norm(cross(m.position(t[1]) - m.position(t[0]), m.position(t[2]) - m.position(t[0])));
  return a;
}

// Vertices of a closed genus-0 mesh of equilateral triangles with this edge over this area.
double expected_vertices(double area, double edge) {
  return area / (std::sqrt(3.0) / 4 * edge * edge) / 2 + 2;
}

using RemeshRun = refine::testing::PhantomRun;

RemeshRun remeshing_protocol(const PhantomSpec& spec, double D, double edge_mm, double quality,
                             double min_angle) {
  ProtocolParams pp;
  pp.target_quality = quality;
  pp.target_min_angle_deg = min_angle;
  pp.target_edge_mm = edge_mm;
  pp.smoothing = SmoothingKind::Tangential;
  return refine::testing::run_protocol_on_phantom(spec, D, pp, edge_mm == 0);
}

}  // namespace

TEST(Remesh, SplitsAndCollapsesKeepAValidClosedMesh) {
  const Ellipsoid e = paper_sphere_spec().objects[0];
  Mesh m = initial_mesh(e, InitialMeshSpec{});
  const double L = mean_edge_length(m);
  for (double target : {0.6 * L, 1.8 * L}) {
    Mesh r = m;
    RemeshParams p;
    p.target_edge_mm = target;
    const auto s = remesh_resolution(r, p);
    EXPECT_NO_THROW(validate_mesh(r, "remeshed"));
    const auto topo = summarize_topology(r);
    EXPECT_TRUE(topo.closed());
    EXPECT_EQ(topo.genus, 0);
    EXPECT_EQ(topo.components, 1);
    if (target < L) {
      EXPECT_GT(s.splits, 0);
      EXPECT_GT(r.n_vertices(), m.n_vertices());
    } else {
      EXPECT_GT(s.collapses, 0);
      EXPECT_LT(r.n_vertices(), m.n_vertices());
    }
    EXPECT_EQ(s.vertices_after, static_cast<int>(r.n_vertices()));
  }
}

TEST(Remesh, TetrahedronCannotCollapse) {
  // Every collapse of a tetrahedron would leave two triangles glued back to back; the
  // operator must refuse them all.
  Mesh t = Mesh::from_soup(
      {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}},
      "tetrahedron");
  RemeshParams p;
  p.target_edge_mm = 100;
  const auto s = remesh_resolution(t, p);
  EXPECT_EQ(s.collapses, 0);
  EXPECT_EQ(t.n_vertices(), 4u);
  EXPECT_NO_THROW(validate_mesh(t, "tetrahedron"));
}

// RM leaves a hub's edges to ES (edge_collapse.h): a double cone's needles, 33 mm long for a
// target of 1 mm, are not split, while the ring's edges (2.9 mm) are, each adding a needle.
TEST(Remesh, LeavesTheEdgesOfAFanPoleToEs) {
  const int valence = 64;
  const TriangleSoup cone = refine::testing::double_cone_soup(valence, 30, 12);
  Mesh m = Mesh::from_soup(cone, "double cone");
  RemeshParams p;
  p.target_edge_mm = 1;
  const auto s = remesh_resolution(m, p);
  EXPECT_EQ(s.splits, valence);
  EXPECT_NO_THROW(validate_mesh(m, "remeshed"));
  for (const int pole : {0, 1}) {
    int neighbours = 0, off_the_ring = 0;
    for (const VertexHandle w : m.vv_range(VertexHandle(pole))) {
      ++neighbours;
      off_the_ring += m.point(w).z != 0;
    }
    EXPECT_EQ(neighbours, 2 * valence) << "pole " << pole;
    EXPECT_EQ(off_the_ring, 0) << "pole " << pole;
  }
}

TEST(Smoothing, TangentialMovesStayInTheTangentPlane) {
  const Ellipsoid e = paper_sphere_spec().objects[0];
  InitialMeshSpec ms;
  ms.max_deviation_mm = 0;  // on the sphere, jittered along it
  const Mesh m = initial_mesh(e, ms);
  SmoothingParams tangential, centroid;
  tangential.kind = SmoothingKind::Tangential;
  const auto t = smoothing_targets(m, tangential);
  const auto c = smoothing_targets(m, centroid);
  double radial_t = 0, radial_c = 0;
  for (std::size_t v = 0; v < m.n_vertices(); ++v) {
    radial_t += std::abs(norm(t[v] - e.centre) - 12.5);
    radial_c += std::abs(norm(c[v] - e.centre) - 12.5);
  }
  radial_t /= static_cast<double>(m.n_vertices());
  radial_c /= static_cast<double>(m.n_vertices());
  std::printf("off the sphere after one step: tangential %.4f mm, centroid %.4f mm\n", radial_t,
              radial_c);
  // S_C shrinks the sphere by a fraction of the edge; S_T leaves only the second-order
  // lift of a tangent move off a curved surface.
  EXPECT_LT(radial_t, 0.25 * radial_c);
}

TEST(Protocol, RemeshingReachesBothTargetsKeepingAccuracy) {
  struct Case {
    const char* name;
    PhantomSpec spec;
    double D;
    double max_mean_abs;  // voxel: 1.5x the measured figure
  };
  // Measured |d| 0.0019, 0.0263 (seeded noise), 0.0059 voxel (ED alone 0.0017, 0.0267, 0.0062).
  std::vector<Case> cases;
  cases.push_back({"clean sphere", paper_sphere_spec(), 3, 0.0029});
  cases.push_back({"noisy sphere", paper_sphere_spec(), 3, 0.04});
  cases.back().spec.noise_sigma = 10;
  PhantomSpec ell;
  ell.size = {80, 80, 40};
  ell.spacing = {0.8, 0.8, 2.0};
  ell.origin = {-31.7, 12.25, 100.5};
  Ellipsoid e;
  e.centre =
      Volume(ell.size, ell.spacing, ell.origin, ell.direction).index_to_world({39.5, 39.5, 19.5});
  e.semi_axes = {18, 13, 24};
  ell.objects = {e};
  cases.push_back({"anisotropic ellipsoid", ell, 4, 0.009});
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const RemeshRun run = remeshing_protocol(c.spec, c.D, 0, 0.95, 30);
    const auto& r = run.result;
    EXPECT_TRUE(r.target_reached) << r.stop_reason;
    expect_sound(r, c.name);
    const double voxel = c.spec.spacing.x > c.spec.spacing.z ? c.spec.spacing.x : c.spec.spacing.z;
    const double err = vertex_error(r.mesh, c.spec.objects[0]).mean_abs / voxel;
    const double ed_err = run.ed_only_mean_abs / voxel;
    const double edge = r.initial_quality.edge_mm.mean;
    const double expected = expected_vertices(mesh_area(r.mesh), edge);
    std::printf(
        "%s: q %.4f, min angle %.2f, |d| %.4f voxel (ED alone %.4f), %zu vertices for "
        "%.0f expected\n",
        c.name, r.final_quality.q_area.mean, r.final_quality.min_angle_deg.min, err, ed_err,
        r.mesh.n_vertices(), expected);
    EXPECT_GE(r.final_quality.q_area.mean, 0.95);
    EXPECT_GE(r.final_quality.min_angle_deg.min, 30);
    EXPECT_LE(err, c.max_mean_abs);
    EXPECT_NEAR(static_cast<double>(r.mesh.n_vertices()), expected, 0.15 * expected);
    EXPECT_EQ(r.rows[r.rows.size() - 2].operation, "ED");  // accuracy is ED's last word
  }
}

TEST(Protocol, VertexCountFollowsTheTargetEdgeLength) {
  for (double edge : {1.6, 3.0}) {
    const RemeshRun run = remeshing_protocol(paper_sphere_spec(), 3, edge, 0.9, 0);
    const auto& r = run.result;
    EXPECT_TRUE(r.target_reached) << r.stop_reason;
    const double expected = expected_vertices(4 * M_PI * 12.5 * 12.5, edge);
    std::printf("edge %.1f mm: %zu vertices for %.0f expected, mean edge %.3f mm\n", edge,
                r.mesh.n_vertices(), expected, r.final_quality.edge_mm.mean);
    EXPECT_NEAR(static_cast<double>(r.mesh.n_vertices()), expected, 0.15 * expected);
    EXPECT_NEAR(r.final_quality.edge_mm.mean, edge, 0.15 * edge);
  }
}

TEST(Protocol, UnreachableAngleTargetIsNamed) {
  const RemeshRun run = remeshing_protocol(paper_sphere_spec(), 3, 0, 0.8, 55);
  EXPECT_FALSE(run.result.target_reached);
  EXPECT_NE(run.result.stop_reason.find("min angle"), std::string::npos) << run.result.stop_reason;
  // The smallest angle a remeshing cycle ends with is a draw: a plateau takes three cycles in
  // a row without progress.
  EXPECT_NE(run.result.stop_reason.find("(nor in the 2 before it)"), std::string::npos)
      << run.result.stop_reason;
  int cycle_ends = 0;  // a cycle ends with ED and ES
  for (std::size_t k = 1; k < run.result.rows.size(); ++k)
    cycle_ends += run.result.rows[k].operation == "ES" && run.result.rows[k - 1].operation == "ED";
  std::printf("%d cycle ends: %s\n", cycle_ends, run.result.stop_reason.c_str());
  expect_sound(run.result, "unreachable angle");
}

namespace {

// A torus (R 20, r 7 voxels) tilted out of the grid axes, blurred, biased and noisy.
PhantomSpec biased_torus(Torus& t) {
  PhantomSpec spec;
  spec.size = {80, 80, 50};
  spec.psf_sigma_mm = 1;
  spec.bias_amplitude = 0.2;
  spec.noise_sigma = 5;
  spec.subsamples = 6;
  const double c = std::cos(0.4), s = std::sin(0.4);
  t.centre = {39.5, 39.5, 24.5};
  t.rotation = Mat3{{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
  t.major_radius = 20;
  t.minor_radius = 7;
  spec.tori = {t};
  return spec;
}

}  // namespace

TEST(Protocol, BiasedTorusKeepsGenusAndReachesBothTargets) {
  Torus t;
  const PhantomSpec spec = biased_torus(t);
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.max_deviation_mm = 3;
  const Mesh initial = initial_mesh(t, ms);
  ASSERT_EQ(summarize_topology(initial).genus, 1);
  EXPECT_LE(vertex_error(initial, t).max_abs, 3 + 1e-9);
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  ep.psf = parse_point_spread("1");
  const ScaleSpaceEdgeDetector ed(v, ep);
  Mesh ed_only = initial;
  ed.apply(ed_only);
  const auto e_ed = vertex_error(ed_only, t);
  ProtocolParams pp;
  pp.target_quality = 0.95;
  pp.target_min_angle_deg = 30;
  pp.target_edge_mm = mean_edge_length(initial);
  pp.smoothing = SmoothingKind::Tangential;
  const auto r = run_protocol(initial, ed, pp);
  const auto e = vertex_error(r.mesh, t);
  std::printf(
      "biased torus: ED alone |d| %.4f signed %.4f; remeshed q %.4f min angle %.2f "
      "|d| %.4f voxel, %zu -> %zu vertices\n",
      e_ed.mean_abs, e_ed.signed_mean, r.final_quality.q_area.mean,
      r.final_quality.min_angle_deg.min, e.mean_abs, initial.n_vertices(), r.mesh.n_vertices());
  EXPECT_LE(e_ed.mean_abs, 0.03);  // measured 0.0276 (the README's figure): within 1.1x
  EXPECT_TRUE(r.target_reached) << r.stop_reason;
  expect_sound(r, "biased torus", 1);
  EXPECT_LE(e.mean_abs, 0.04);  // measured 0.0268 (seeded noise); 1.5x
}

TEST(Protocol, RemeshCollapseThatWouldCrossANearbySheetIsRefused) {
  // Two concentric spheres 0.05 mm apart: collapsing edges of the outer one puts midpoints
  // of its chords inside the inner one; each such collapse is refused, the others are made.
  Ellipsoid inner;
  inner.centre = {20, 20, 20};
  inner.semi_axes = {10, 10, 10};
  Ellipsoid outer = inner;
  outer.semi_axes = {10.05, 10.05, 10.05};
  InitialMeshSpec ms;
  ms.max_deviation_mm = 0;
  ms.tangential_jitter = 0;
  ms.flip_fraction = 0;
  TriangleSoup both = initial_mesh(inner, ms).to_soup();
  append(both, initial_mesh(outer, ms).to_soup());
  Mesh m = Mesh::from_soup(both, "two spheres");
  ASSERT_EQ(count_self_intersections(m), 0);
  Mesh direct = m;
  RemeshParams rp;
  rp.target_edge_mm = 3 * mean_edge_length(m);
  rp.prevent_crossings = false;
  remesh_resolution(direct, rp);
  ASSERT_GT(count_self_intersections(direct), 0) << "the fixture no longer provokes a crossing";
  Mesh guarded = m;
  rp.prevent_crossings = true;
  const RemeshStats gs = remesh_resolution(guarded, rp);
  EXPECT_EQ(count_self_intersections(guarded), 0);
  EXPECT_GT(gs.refused_crossing, 0);
  EXPECT_GT(gs.collapses, 0);

  const Volume flat({40, 40, 40}, {1, 1, 1}, {0, 0, 0}, identity3());
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(flat, ep);
  ProtocolParams pp;
  pp.explicit_steps = {Operation::Remesh};
  pp.target_edge_mm = rp.target_edge_mm;
  const auto r = run_protocol(m, ed, pp);
  EXPECT_FALSE(r.rows.back().rejected);
  EXPECT_GT(r.rows.back().collapses, 0);
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
}

TEST(Protocol, AdaptiveSizingBoundsTheDeviationWithFewerVertices) {
  PhantomSpec spec;
  spec.size = {40, 40, 70};
  Ellipsoid e;
  e.centre = {19.5, 19.5, 34.5};
  e.semi_axes = {8, 8, 24};  // curvature 0.375/mm at the tips, 0.014-0.125 at the waist
  spec.objects = {e};
  // The chord error of each triangle apart from ED's error at its corners: how far its
  // centroid lies from the surface beyond the mean of its corners' distances.
  auto centroid_deviation = [&](const Mesh& m) {
    double worst = 0;
    for (const auto& t : m.triangles()) {
      const Vec3& a = m.position(t[0]);
      const Vec3& b = m.position(t[1]);
      const Vec3& c = m.position(t[2]);
      const double corners =
          (signed_distance(e, a) + signed_distance(e, b) + signed_distance(e, c)) / 3;
      worst = std::max(worst, std::abs(signed_distance(e, (a + b + c) / 3.0) - corners));
    }
    return worst;
  };
  const double delta = 0.02;
  ProtocolParams adaptive;
  adaptive.target_quality = 0.9;
  adaptive.max_deviation_mm = delta;
  adaptive.smoothing = SmoothingKind::Tangential;
  const auto a = refine::testing::run_protocol_on_phantom(spec, 3, adaptive, true);
  EXPECT_TRUE(a.result.target_reached) << a.result.stop_reason;
  expect_sound(a.result, "adaptive");
  // A uniform mesh with the adaptive mesh's smallest edges everywhere would need far more
  // vertices; one with as many vertices as the adaptive mesh strays farther at the tips.
  ProtocolParams uniform = adaptive;
  uniform.max_deviation_mm = 0;
  uniform.target_edge_mm = a.result.final_quality.edge_mm.mean;
  const auto u = refine::testing::run_protocol_on_phantom(spec, 3, uniform);
  const double dev_a = centroid_deviation(a.result.mesh), dev_u = centroid_deviation(u.result.mesh);
  // A uniform mesh sized as the adaptive one is at the tips (L^2 kappa / 6 = delta, kappa
  // 24 / 8^2 = 0.375/mm the largest curvature) over the same area.
  const double tip_edge = std::sqrt(6 * delta / 0.375);
  const double uniform_at_tips = expected_vertices(mesh_area(a.result.mesh), tip_edge);
  std::printf(
      "adaptive (max deviation %.3f mm): %zu vertices, worst centroid %.4f mm (%.2f x); uniform "
      "at its mean edge: %zu vertices, worst centroid %.4f mm; uniform at the tips' %.3f mm "
      "edge: %.0f vertices\n",
      delta, a.result.mesh.n_vertices(), dev_a, dev_a / delta, u.result.mesh.n_vertices(), dev_u,
      tip_edge, uniform_at_tips);
  // The README's promise: edges run to 4/3 of their target before a split ((4/3)^2 = 1.78 of
  // the chord error), so the worst triangle strays up to about twice the bound. Measured
  // 1.61 x, then 2.00 x once ED's held-back retry changed the run's path: the worst of some
  // 5000 triangles moves by tenths with the path, hence 10 % over twice.
  EXPECT_LE(dev_a, 2.2 * delta);
  // With fewer vertices: measured 2699, against 7125 for the uniform mesh at the tips' size
  // (0.38; 1.3x margin).
  EXPECT_LT(static_cast<double>(a.result.mesh.n_vertices()), 0.5 * uniform_at_tips);
  // And a uniform mesh of about as many vertices (measured 2509, 0.93 of them) strays farther:
  // measured 0.0574 mm, dev_a / dev_u = 0.56 (1.34x margin).
  EXPECT_NEAR(static_cast<double>(u.result.mesh.n_vertices()),
              static_cast<double>(a.result.mesh.n_vertices()), 0.15 * a.result.mesh.n_vertices());
  EXPECT_LT(dev_a, 0.75 * dev_u);
}

TEST(Remesh, NoCollapseLeavesTwoTrianglesOnTheSameCorners) {
  // OpenMesh's link condition lets a tetrahedron's edges collapse (the two common neighbours
  // are the edge's own opposite corners), into two triangles back to back; a small component
  // RM wears down to four vertices must stay a tetrahedron.
  Mesh t = Mesh::from_soup(
      {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}},
      "tetrahedron");
  int link_ok = 0;
  for (const HalfedgeHandle h : t.halfedges()) {
    link_ok += t.is_collapse_ok(h);
    EXPECT_FALSE(collapse_keeps_manifold(t, h));
  }
  EXPECT_GT(link_ok, 0);
  // An octahedron's collapses are sound: each edge's opposite corners have four neighbours.
  Mesh o = Mesh::from_soup(
      {{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}},
       {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}}},
      "octahedron");
  for (const HalfedgeHandle h : o.halfedges()) EXPECT_TRUE(collapse_keeps_manifold(o, h));
}

// RM collapses short edges on an open boundary too: along the boundary, each merged vertex kept
// where one of the two was, and an inner end into its boundary neighbour, which stays; corners
// stay. A flat 12 x 12 grid of unit squares, slightly bent so that it is not a plane, remeshed
// to an edge of 3: its boundary edges, all under 4/5 of that, go (they used to stay, and their
// triangles became needles).
TEST(Remesh, ShortEdgesOnTheOpenBoundaryCollapseAlongIt) {
  const int n = 12;
  TriangleSoup soup;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      soup.positions.push_back({double(i), double(j), 0.01 * (i - 6.0) * (i - 6.0)});
  auto at = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      soup.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      soup.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  Mesh m = Mesh::from_soup(soup, "grid");
  std::vector<Vec3> boundary_before;
  for (const VertexHandle v : m.vertices())
    if (m.is_boundary(v)) boundary_before.push_back(m.point(v));
  ASSERT_EQ(boundary_before.size(), 4u * n);
  RemeshParams p;
  p.target_edge_mm = 3;
  for (int pass = 0; pass < 3; ++pass) remesh_resolution(m, p);  // as the protocol's cycles do
  EXPECT_NO_THROW(validate_mesh(m, "remeshed"));
  const TopologySummary topo = summarize_topology(m.to_soup());
  EXPECT_EQ(topo.components, 1);
  EXPECT_EQ(topo.boundary_loops, 1);
  EXPECT_EQ(topo.genus, 0);
  int boundary_after = 0, corners = 0;
  for (const VertexHandle v : m.vertices()) {
    if (!m.is_boundary(v)) continue;
    ++boundary_after;
    const Vec3 q = m.point(v);
    EXPECT_NE(std::find(boundary_before.begin(), boundary_before.end(), q), boundary_before.end())
        << "boundary vertex " << v.idx() << " moved";
    corners += (q.x == 0 || q.x == n) && (q.y == 0 || q.y == n);
  }
  EXPECT_EQ(corners, 4);
  // Every boundary edge was under 4/5 of the target: at most about one in two stays.
  EXPECT_LE(boundary_after, 2 * n);
  EXPECT_GE(boundary_after, 4 * n / 3 / 2);
}

// A vertex inside a triangle (valence 3, its edges short for the target) merges into a
// neighbour, which stays, so that the triangle is as it was. A lattice of equilateral
// triangles of edge 1, slightly bent, with vertices put a little off the centroids of some
// inner triangles, remeshed to a target of 0.95. Meeting half way moved a lattice vertex off
// its place, or, where that stretched the kept end's edges over the split threshold (1.27),
// left the vertex, blocking a 30-degree target (its triangles' smallest angle is 30 at best).
TEST(Remesh, AVertexOfValenceThreeMergesIntoANeighbourThatStays) {
  const int n = 12;
  TriangleSoup soup;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = i + 0.5 * j, y = j * std::sqrt(3.0) / 2;
      soup.positions.push_back({x, y, 0.01 * (x - 9) * (x - 9)});
    }
  auto at = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      soup.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      soup.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  const std::vector<Vec3> lattice = soup.positions;
  int inserted = 0;
  for (int j = 2; j < n - 2; j += 3)
    for (int i = 2; i < n - 2; i += 3) {
      const std::size_t f = 2 * static_cast<std::size_t>(j * n + i);
      const Triangle t = soup.triangles[f];
      const Vec3 a = soup.positions[t[0]], b = soup.positions[t[1]], c = soup.positions[t[2]];
      refine::testing::insert_vertex_in_triangle(soup, f, (a + b + c) / 3.0 + (a - c) * 0.05);
      ++inserted;
    }
  ASSERT_EQ(inserted, 9);
  Mesh m = Mesh::from_soup(soup, "lattice with vertices inside triangles");
  RemeshParams p;
  p.target_edge_mm = 0.95;
  const RemeshStats s = remesh_resolution(m, p);
  EXPECT_EQ(s.splits, 0);
  EXPECT_EQ(s.collapses, inserted);
  EXPECT_NO_THROW(validate_mesh(m, "remeshed"));
  ASSERT_EQ(m.n_vertices(), lattice.size());
  for (const VertexHandle v : m.vertices())
    EXPECT_EQ(m.point(v), lattice[v.idx()]) << "lattice vertex " << v.idx() << " moved";
}

// A valence-3 vertex merges away only where it is no tip: at a twentieth of the triangle's
// longest edge off its neighbours' plane it is removable, at a fifth (a cone's apex, which the
// merge would cut off; RM's 30-degree turn guard lets it through up to a sixth) it is not;
// a vertex of valence 4 or of the open boundary never is.
TEST(Remesh, OnlyAFlatVertexOfValenceThreeIsRemovable) {
  auto fan = [](double height, bool closed_below) {
    TriangleSoup soup;
    soup.positions = {{0, 0, 0}, {2, 0, 0}, {1, std::sqrt(3.0), 0}, {1, 1 / std::sqrt(3.0), 0}};
    soup.positions[3].z = height * 2;  // the longest neighbour edge is 2
    soup.triangles = {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    if (closed_below) soup.triangles.push_back({0, 2, 1});  // a tetrahedron: v is inner
    return Mesh::from_soup(soup, "valence-3 fan");
  };
  EXPECT_TRUE(is_removable_valence_three(fan(0.05, true), VertexHandle(3)));
  EXPECT_TRUE(is_removable_valence_three(fan(-0.05, true), VertexHandle(3)));
  EXPECT_FALSE(is_removable_valence_three(fan(0.2, true), VertexHandle(3)));
  EXPECT_FALSE(is_removable_valence_three(fan(0.05, false), VertexHandle(0)));  // boundary
  Mesh o = Mesh::from_soup(
      {{{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 0.1}, {0, 0, -1}},
       {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}}},
      "flat-topped octahedron");
  EXPECT_FALSE(is_removable_valence_three(o, VertexHandle(4)));  // valence 4
}
