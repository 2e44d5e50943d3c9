// ES and S on meshes with known answers.
#include <gtest/gtest.h>

#include <random>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/edge_swap.h"
#include "refine/ops/smoothing.h"
#include "refine/phantom/phantom.h"
#include "refine/quality/quality.h"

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

TEST(EdgeSwap, SecondRunFindsNothingToSwap) {
  Mesh m = poor_sphere();
  swap_edges(m);
  const long long r = total_relaxation_index(m);
  const auto s = swap_edges(m);
  EXPECT_EQ(s.swaps, 0);
  EXPECT_EQ(total_relaxation_index(m), r);
}

TEST(EdgeSwap, BoundaryEdgesAreNeverSwapped) {
  Mesh m = jittered_grid(6, 0.0, 1);
  const auto edges_before = edge_list(m.to_soup());
  swap_edges(m);
  const auto edges_after = edge_list(m.to_soup());
  for (const auto& e : edges_before)
    if (e.face_count == 1) {
      const bool kept = std::any_of(
          edges_after.begin(), edges_after.end(),
          [&](const EdgeRecord& f) { return f.a == e.a && f.b == e.b && f.face_count == 1; });
      EXPECT_TRUE(kept) << e.a << "-" << e.b;
    }
  EXPECT_NO_THROW(validate_mesh(m, "grid"));
}

TEST(EdgeSwap, ValenceThreeVerticesKeepTheirEdges) {
  // In a tetrahedron every swap would create a duplicate edge: none may happen.
  Mesh tet = Mesh::from_soup(
      {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}},
      "tetrahedron");
  const auto s = swap_edges(tet);
  EXPECT_EQ(s.swaps, 0);
  EXPECT_NO_THROW(validate_mesh(tet, "tet"));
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
