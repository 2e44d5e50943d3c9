// ES and S on meshes with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/edge_swap.h"
#include "refine/ops/smoothing.h"
#include "refine/phantom/phantom.h"
#include "refine/quality/quality.h"
#include "test_support.h"

using namespace refine;

namespace {

Mesh poor_sphere(std::uint64_t seed = 7) {
  Ellipsoid e;
  e.centre = {1, 2, 3};
  e.semi_axes = {10, 10, 10};
  InitialMeshSpec s;
  s.seed = seed;
  s.max_deviation_mm = 0;  // on the sphere: only connectivity and tangential jitter are poor
  return initial_mesh(e, s);
}

// A planar n x n grid in z = 0 with jittered interior vertices (boundary fixed).
Mesh jittered_grid(int n, double jitter, std::uint64_t seed) {
  TriangleSoup m;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const bool inner = i > 0 && j > 0 && i < n - 1 && j < n - 1;
      m.positions.push_back({i + (inner ? u(rng) : 0.0), j + (inner ? u(rng) : 0.0), 0});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({a, d, c});
    }
  return Mesh::from_soup(m, "grid");
}

// A half-disc fan: centre 0 at the origin, rim vertices 1..n+1 on the unit half circle; all
// vertices are on the boundary.
Mesh half_disc_fan(int n) {
  TriangleSoup m;
  m.positions.push_back({0, 0, 0});
  for (int k = 0; k <= n; ++k)
    m.positions.push_back({std::cos(M_PI * k / n), std::sin(M_PI * k / n), 0});
  for (int k = 0; k < n; ++k) m.triangles.push_back({0, k + 1, k + 2});
  return Mesh::from_soup(m, "fan");
}

// A cylinder of three rings of n vertices (rows 0 and 2 its boundary, the middle row turned
// by half a step) cut into near-equilateral triangles: every middle vertex has valence 6,
// every boundary vertex valence 4. Vertex r * n + i is vertex i of row r.
Mesh lattice_cylinder(int n) {
  TriangleSoup m;
  const double radius = n / (2 * M_PI), h = std::sqrt(3.0) / 2;
  for (int r = 0; r < 3; ++r)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * (i + (r == 1 ? 0.5 : 0.0)) / n;
      m.positions.push_back({radius * std::cos(a), radius * std::sin(a), r * h});
    }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n, b0 = i, b1 = j, m0 = n + i, m1 = n + j, t0 = 2 * n + i,
              t1 = 2 * n + j;
    m.triangles.push_back({b0, b1, m0});
    m.triangles.push_back({b1, m1, m0});
    m.triangles.push_back({m0, t1, t0});
    m.triangles.push_back({m0, m1, t1});
  }
  return Mesh::from_soup(m, "cylinder");
}

std::vector<std::size_t> valences(const Mesh& m) {
  std::vector<std::size_t> v;
  for (const VertexHandle h : m.vertices()) v.push_back(m.valence(h));
  return v;
}

int count_folded(const Mesh& m) {
  int n = 0;
  for (const Vec3& nrm : triangle_normals(m)) n += nrm.z < 0;
  return n;
}

}  // namespace

TEST(EdgeSwap, NeverIncreasesRelaxationIndexAndKeepsMeshValid) {
  for (std::uint64_t seed : {1, 2, 3}) {
    Mesh m = poor_sphere(seed);
    const int intersections_before = count_self_intersections(m);
    const auto before_topo = summarize_topology(m);
    const long long r0 = total_relaxation_index(m);
    const auto s = swap_edges(m);
    EXPECT_GT(s.swaps, 0);
    EXPECT_EQ(s.relaxation_before, r0);
    EXPECT_LT(s.relaxation_after, s.relaxation_before);
    EXPECT_EQ(s.relaxation_after, total_relaxation_index(m));
    EXPECT_NO_THROW(validate_mesh(m, "swapped"));
    const auto topo = summarize_topology(m);
    EXPECT_EQ(topo.genus, before_topo.genus);
    EXPECT_EQ(topo.triangles, before_topo.triangles);
    EXPECT_EQ(count_self_intersections(m), intersections_before);
    EXPECT_EQ(intersections_before, 0);
  }
}

// With a smallest-angle target, a pair of triangles with an angle below it is swapped when
// that raises its smallest angle, and valence swaps never push a pair below it: on the poor
// sphere fewer triangles stay under it than with valences alone, the smallest angle is no
// lower, and nothing folds.
TEST(EdgeSwap, AngleTargetRaisesTheSmallestAngle) {
  for (std::uint64_t seed : {1, 2}) {
    Mesh valences = poor_sphere(seed), angles = valences;
    swap_edges(valences);
    EdgeSwapParams p;
    p.min_angle_deg = 30;
    const auto s = swap_edges(angles, p);
    EXPECT_GT(s.for_angle, 0);
    auto under = [](const Mesh& m, double deg) {
      int n = 0;
      for (const FaceHandle f : m.faces()) {
        const Triangle t = m.triangle(f);
        n += triangle_quality(m.position(t[0]), m.position(t[1]), m.position(t[2])).min_angle_deg <
             deg;
      }
      return n;
    };
    EXPECT_GE(measure_quality(angles).min_angle_deg.min,
              measure_quality(valences).min_angle_deg.min);
    // Measured 207 vs 479 and 197 vs 461 triangles.
    EXPECT_LT(under(angles, 30), 0.65 * under(valences, 30)) << "seed " << seed;
    EXPECT_NO_THROW(validate_mesh(angles, "swapped for angles"));
    EXPECT_EQ(count_self_intersections(angles), 0);
    EXPECT_EQ(summarize_topology(angles).genus, 0);
  }
}

TEST(EdgeSwap, SecondRunFindsNothingToSwap) {
  Mesh m = poor_sphere();
  swap_edges(m);
  const long long r = total_relaxation_index(m);
  const auto s = swap_edges(m);
  EXPECT_EQ(s.swaps, 0);
  EXPECT_EQ(total_relaxation_index(m), r);
}

// ES's boundary rule: a boundary vertex is ideal at valence 4 (a regular triangulation's),
// not 6. On the lattice cylinder every vertex is ideal, R = 0, and ES must leave it alone;
// counting the boundary vertices against 6 would swap each middle-row edge (its two rim
// vertices 4 -> 5 gain 3 each, its ends 6 -> 5 lose 1 each). One such swap made by hand
// (R = 4) is undone.
TEST(EdgeSwap, BoundaryVerticesAreIdealAtValenceFour) {
  constexpr int n = 16;
  const Mesh lattice = lattice_cylinder(n);
  EXPECT_EQ(total_relaxation_index(lattice), 0);
  Mesh m = lattice;
  EXPECT_EQ(swap_edges(m).swaps, 0);
  EXPECT_EQ(valences(m), valences(lattice));

  Mesh perturbed = lattice;
  const EdgeHandle middle =
      perturbed.edge_handle(perturbed.find_halfedge(VertexHandle(n + 3), VertexHandle(n + 4)));
  ASSERT_TRUE(middle.is_valid());
  ASSERT_TRUE(perturbed.is_flip_ok(middle));
  perturbed.flip(middle);
  EXPECT_EQ(total_relaxation_index(perturbed), 4);
  const auto s = swap_edges(perturbed);
  EXPECT_EQ(s.swaps, 1);
  EXPECT_EQ(s.relaxation_after, 0);
  EXPECT_EQ(valences(perturbed), valences(lattice));
  EXPECT_NO_THROW(validate_mesh(perturbed, "cylinder"));
}

// ES never takes an edge from a vertex of valence 3. Inside a closed mesh OpenMesh refuses
// such a flip anyway (the new edge exists already); on the boundary it is legal and leaves the
// vertex with one triangle. On the half-disc fan every rim vertex but the two ends has valence
// 3, and swapping the centre's edges lowers R (centre 7 -> 6 of ideal 4: -5; rim end 2 -> 3:
// -3; next rim vertex 3 -> 4: -1; the swapped rim vertex 3 -> 2: +3): the guard alone refuses.
TEST(EdgeSwap, ValenceThreeVerticesKeepTheirEdges) {
  const Mesh fan = half_disc_fan(6);
  Mesh by_hand = fan;
  const EdgeHandle spoke =
      by_hand.edge_handle(by_hand.find_halfedge(VertexHandle(0), VertexHandle(2)));
  ASSERT_TRUE(by_hand.is_flip_ok(spoke));
  by_hand.flip(spoke);
  ASSERT_EQ(total_relaxation_index(by_hand), total_relaxation_index(fan) - 6);
  Mesh m = fan;
  EXPECT_EQ(swap_edges(m).swaps, 0);
  EXPECT_EQ(valences(m), valences(fan));
}

// A fan pole is thinned in rounds: in one pass every other of its edges is swapped, so that no
// triangle at the pole spans more than two steps of the ring (its edges swapped in turn merged
// into one triangle that widened at every swap, and took in the crossing index anew each time).
TEST(EdgeSwap, AFanPoleIsThinnedEveryOtherEdgeAPass) {
  const int n = 200;
  const TriangleSoup cone = refine::testing::double_cone_soup(n);
  Mesh m = Mesh::from_soup(cone, "double cone");
  EdgeSwapParams one_pass;
  one_pass.max_passes = 1;
  const EdgeSwapStats s = swap_edges(m, one_pass);
  EXPECT_GT(s.swaps, n / 2);  // about half of each pole's edges
  int widest = 0;
  for (const FaceHandle f : m.faces()) {
    const Triangle t = m.triangle(f);
    for (int k = 0; k < 3; ++k) {
      if (t[k] > 1) continue;  // the steps of the ring between the other two corners
      const int a = t[(k + 1) % 3] - 2, b = t[(k + 2) % 3] - 2;
      widest = std::max(widest, std::min(std::abs(a - b), n - std::abs(a - b)));
    }
  }
  EXPECT_EQ(widest, 2);
}

TEST(Smoothing, LaplacianInvertsWhereCentroidDoesNot) {
  // A star-shaped but strongly non-convex one-ring: the mean of the neighbours lies outside
  // the ring's kernel, so S_L folds a triangle; S_C moves only 2/3 of the way and stays inside
  // the region bounded by the triangle centroids. The ring is the open boundary (fixed).
  const Mesh start = Mesh::from_soup(
      {{{0, 0, 0}, {3.41, 3.65, 0}, {-0.3, 0.05, 0}, {-4.18, -2.75, 0}, {0.26, -0.15, 0}},
       {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}}},
      "star");
  ASSERT_EQ(count_folded(start), 0);
  Mesh laplacian = start, centroid = start;
  const auto sl = smooth(laplacian, {SmoothingKind::Laplacian, 1});
  EXPECT_GT(sl.inverted, 0);
  EXPECT_EQ(count_folded(laplacian), sl.inverted);
  const auto sc = smooth(centroid, {SmoothingKind::Centroid, 1});
  EXPECT_EQ(sc.inverted, 0);
  EXPECT_EQ(count_folded(centroid), 0);
  // And S_C did move the vertex (it is not the safeguard freezing it).
  EXPECT_GT(norm(centroid.position(0) - start.position(0)), 0.1);
}

TEST(Smoothing, CentroidIsOneThirdPlusTwoThirdsLaplacian) {
  const Mesh start = jittered_grid(5, 0.3, 11);
  Mesh a = start, b = start;
  smooth(a, {SmoothingKind::Laplacian, 1});
  smooth(b, {SmoothingKind::Centroid, 1});
  for (std::size_t v = 0; v < start.n_vertices(); ++v)
    EXPECT_LE(norm(b.position(v) - (start.position(v) / 3.0 + a.position(v) * (2.0 / 3.0))), 1e-12);
}

TEST(Smoothing, ImprovesQualityTracksTravelAndIgnoresThreadCount) {
  Mesh m1 = poor_sphere(), m2 = poor_sphere();
  const double q0 = measure_quality(m1).q_area.mean;
  std::vector<double> travel(m1.n_vertices(), 0.0);
  const auto s = smooth(m1, {SmoothingKind::Centroid, 1}, &travel);
  smooth(m2, {SmoothingKind::Centroid, 2});
  EXPECT_GT(measure_quality(m1).q_area.mean, q0);
  EXPECT_EQ(s.inverted, 0);
  double max_travel = 0;
  for (double t : travel) max_travel = std::max(max_travel, t);
  EXPECT_NEAR(max_travel, s.max_move_mm, 1e-12);
  for (std::size_t v = 0; v < m1.n_vertices(); ++v)
    EXPECT_EQ(norm(m1.position(v) - m2.position(v)), 0.0);
}
