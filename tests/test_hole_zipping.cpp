// Zipping slits (hole_zipping.h): a slit's two rims welded into one seam, a round hole left
// to the filling, no bow tie between sheets side by side, no weld of a flagged vertex, and no
// weld that would make the mesh cross itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/hole_zipping.h"
#include "refine/mesh/mesh_checks.h"

using namespace refine;

namespace {

// A flat n x n grid of unit squares in z = 0, two counter-clockwise triangles a square.
// `slit`: the vertices (3..5, 4) are doubled for the squares below row 4 and the copies
// moved `gap` down, so that a slit runs from (2, 4) to (6, 4). `skip_square`: squares
// (i, j) with this true are left out (a hole).
struct Grid {
  TriangleSoup mesh;
  int n = 8;
  int at(int i, int j) const { return j * (n + 1) + i; }
};

Grid grid(bool slit, double gap, bool (*skip_square)(int, int) = nullptr) {
  Grid g;
  for (int j = 0; j <= g.n; ++j)
    for (int i = 0; i <= g.n; ++i) g.mesh.positions.push_back({double(i), double(j), 0});
  std::vector<int> copy(g.mesh.positions.size(), -1);
  if (slit)
    for (int i = 3; i <= 5; ++i) {
      copy[g.at(i, 4)] = static_cast<int>(g.mesh.positions.size());
      g.mesh.positions.push_back({double(i), 4 - gap, 0});
    }
  for (int j = 0; j < g.n; ++j)
    for (int i = 0; i < g.n; ++i) {
      if (skip_square && skip_square(i, j)) continue;
      // The squares below the slit take the copies of their top corners.
      auto v = [&](int a, int b) {
        const int w = g.at(a, b);
        return j == 3 && b == 4 && copy[w] >= 0 ? copy[w] : w;
      };
      g.mesh.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      g.mesh.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  return g;
}

}  // namespace

TEST(HoleZipping, ASlitIsWeldedIntoOneSeam) {
  Grid g = grid(true, 0.1);
  // A triangle of its own after the slit's copies, far off: its vertices are renumbered when
  // the welded copies go, and a flag on one must follow it.
  const int far = static_cast<int>(g.mesh.positions.size());
  g.mesh.positions.push_back({20, 0, 0});
  g.mesh.positions.push_back({21, 0, 0});
  g.mesh.positions.push_back({20, 1, 0});
  g.mesh.triangles.push_back({far, far + 1, far + 2});
  validate_mesh(g.mesh, "slit");
  ASSERT_EQ(boundary_loops(g.mesh).size(), 3u);  // the grid's rim, the slit, the triangle
  const std::size_t vertices = g.mesh.positions.size();
  std::vector<char> flags(vertices, 0);
  flags[far + 1] = 1;
  const HoleZipStats s = zip_slits(g.mesh, &flags);
  EXPECT_EQ(s.welds, 3);
  EXPECT_EQ(s.closed_edges, 4);  // the slit's four edges on either side, now inner edges
  EXPECT_EQ(s.refused_crossing, 0);
  EXPECT_EQ(g.mesh.positions.size(), vertices - 3);
  validate_mesh(g.mesh, "zipped slit");
  EXPECT_EQ(boundary_loops(g.mesh).size(), 2u);
  EXPECT_TRUE(crossing_pairs(g.mesh).empty());
  // Each weld at the midpoint of its pair.
  int on_seam = 0;
  for (const Vec3& p : g.mesh.positions) on_seam += std::abs(p.y - 3.95) < 1e-12;
  EXPECT_EQ(on_seam, 3);
  ASSERT_EQ(flags.size(), g.mesh.positions.size());
  for (std::size_t v = 0; v < flags.size(); ++v)
    EXPECT_EQ(flags[v] != 0, norm(g.mesh.positions[v] - Vec3{21, 0, 0}) == 0) << v;
}

TEST(HoleZipping, SheetsSideBySideAreNotWeldedIntoBowTies) {
  // Two grids in one plane, 0.1 apart along x = 8: their rims are within a third of an edge
  // all along, but welding a vertex of one to one of the other joins two fans at a point.
  Grid a = grid(false, 0);
  TriangleSoup m = a.mesh;
  const int base = static_cast<int>(m.positions.size());
  for (const Vec3& p : a.mesh.positions) m.positions.push_back({p.x + 8.1, p.y, p.z});
  for (Triangle t : a.mesh.triangles) {
    for (int& c : t) c += base;
    m.triangles.push_back(t);
  }
  validate_mesh(m, "two sheets");
  const TriangleSoup before = m;
  const HoleZipStats s = zip_slits(m);
  EXPECT_EQ(s.welds, 0);
  EXPECT_EQ(m.triangles, before.triangles);
  validate_mesh(m, "two sheets after zipping");
}

TEST(HoleZipping, AFlaggedVertexIsNeverWelded) {
  Grid g = grid(true, 0.1);
  std::vector<char> flags(g.mesh.positions.size(), 0);
  flags[g.at(4, 4)] = 1;  // the slit's middle: the zips from either tip stop short of it
  const HoleZipStats s = zip_slits(g.mesh, &flags);
  EXPECT_EQ(s.welds, 2);
  validate_mesh(g.mesh, "slit zipped up to a cap vertex");
  int flagged = 0;
  for (std::size_t v = 0; v < flags.size(); ++v) {
    if (!flags[v]) continue;
    ++flagged;
    EXPECT_EQ(norm(g.mesh.positions[v] - Vec3{4, 4, 0}), 0);
  }
  EXPECT_EQ(flagged, 1);
}

TEST(HoleZipping, ASlitIsFoundAmongFarFinerRims) {
  // Most of the rim is a sheet of edges a hundredth as long, off to the side: the slit's pairs
  // lie far beyond the finest rim's radius and must still be found (from their own class).
  Grid g = grid(true, 0.1);
  const int base = static_cast<int>(g.mesh.positions.size());
  const int k = 40;  // a k x k sheet of 0.01 mm squares at x = 20
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) g.mesh.positions.push_back({20 + 0.01 * i, 0.01 * j, 0});
  auto at = [&](int i, int j) { return base + j * (k + 1) + i; };
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      g.mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      g.mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  validate_mesh(g.mesh, "slit and a fine sheet");
  const HoleZipStats s = zip_slits(g.mesh);
  EXPECT_EQ(s.welds, 3);
  validate_mesh(g.mesh, "zipped slit and a fine sheet");
  EXPECT_EQ(boundary_loops(g.mesh).size(), 2u);  // the grid's rim and the sheet's
}

TEST(HoleZipping, PairsWhoseEndsDifferInEdgeLengthAreFound) {
  // The slit's upper rim edge (3, 4)-(4, 4) split at (3.5, 4): (3, 4)'s shortest rim edge is
  // half its copy's, so the two ends of that pair are in different radius classes.
  Grid g = grid(true, 0.1);
  const int mid = static_cast<int>(g.mesh.positions.size());
  g.mesh.positions.push_back({3.5, 4, 0});
  const Triangle above{g.at(3, 4), g.at(4, 4), g.at(4, 5)};
  const auto it = std::find(g.mesh.triangles.begin(), g.mesh.triangles.end(), above);
  ASSERT_NE(it, g.mesh.triangles.end());
  *it = {g.at(3, 4), mid, g.at(4, 5)};
  g.mesh.triangles.push_back({mid, g.at(4, 4), g.at(4, 5)});
  validate_mesh(g.mesh, "slit with a split rim edge");
  const HoleZipStats s = zip_slits(g.mesh);
  // (5, 4) and (4, 4) from the tip at (6, 4), (3, 4) from the tip at (2, 4); the three
  // edges left round (3, 4), (3.5, 4) and (4, 4) are for the filling.
  EXPECT_EQ(s.welds, 3);
  validate_mesh(g.mesh, "zipped");
  EXPECT_EQ(boundary_loops(g.mesh).size(), 2u);
}

TEST(HoleZipping, ARoundHoleIsLeftToTheFilling) {
  // A 2 x 2 hole: its rim's vertices lie an edge apart, no slit.
  Grid g = grid(false, 0, [](int i, int j) { return i >= 3 && i < 5 && j >= 3 && j < 5; });
  validate_mesh(g.mesh, "holed grid");
  const TriangleSoup before = g.mesh;
  const HoleZipStats s = zip_slits(g.mesh);
  EXPECT_EQ(s.welds, 0);
  EXPECT_EQ(g.mesh.positions, before.positions);
  EXPECT_EQ(g.mesh.triangles, before.triangles);
  // Nor is a slit wider than a third of its rim's edges zipped.
  Grid wide = grid(true, 0.4);
  EXPECT_EQ(zip_slits(wide.mesh).welds, 0);
}

TEST(HoleZipping, NoWeldMakesTheMeshCrossItself) {
  // A small upright triangle stands in the slit's gap at x = 4 (y = 3.95, between the rims),
  // through z = 0 without touching the grid; the seam would run through it.
  Grid g = grid(true, 0.1);
  const int base = static_cast<int>(g.mesh.positions.size());
  g.mesh.positions.push_back({3.8, 3.95, -1});
  g.mesh.positions.push_back({4.2, 3.95, -1});
  g.mesh.positions.push_back({4.0, 3.95, 1});
  g.mesh.triangles.push_back({base, base + 1, base + 2});
  ASSERT_TRUE(crossing_pairs(g.mesh).empty());
  const HoleZipStats s = zip_slits(g.mesh);
  EXPECT_GT(s.refused_crossing, 0);
  EXPECT_LT(s.welds, 3);
  validate_mesh(g.mesh, "slit with a triangle in it");
  EXPECT_TRUE(crossing_pairs(g.mesh).empty());
  EXPECT_EQ(boundary_loops(g.mesh).size(), 3u);  // the rim, what is left of the slit, the triangle
}
