// Crossing places cut out where the cut is a set of disks (disk_excision.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "refine/mesh/disk_excision.h"
#include "refine/mesh/hole_filling.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "test_support.h"

using namespace refine;

namespace {

using Places = std::vector<std::vector<std::pair<int, int>>>;

// `soup`'s crossing pairs (it must have some) cut as one place; `cap`: vertices on a scan cap.
DiskExcisionStats cut_as_one_place(TriangleSoup& soup, bool may_cut_handles,
                                   const std::vector<int>& cap = {}) {
  const Places place{crossing_pairs(soup)};
  EXPECT_GT(place[0].size(), 0u);
  std::vector<char> on_cap(soup.positions.size(), 0);
  for (const int v : cap) on_cap[v] = 1;
  const DiskExcisionStats s = excise_crossing_disks(soup, on_cap, place, 4, may_cut_handles);
  EXPECT_EQ(on_cap.size(), soup.positions.size());
  return s;
}

// A sphere with vertex 0 pushed through the far side; with `two`, a second such sphere
// beside it (two places).
TriangleSoup folded_sphere(bool two) {
  TriangleSoup soup;
  for (const Vec3& centre : {Vec3{2, -1, 3}, Vec3{40, -1, 3}}) {
    TriangleSoup one = refine::testing::sphere_soup(centre, 10, 3);
    one.positions[0] = centre + (one.positions[0] - centre) * -1.3;
    append(soup, one);
    if (!two) break;
  }
  return soup;
}

std::vector<std::vector<std::pair<int, int>>> by_vertex_place(const TriangleSoup& m) {
  // Pairs grouped by shared corners, as crossing_excision groups them.
  const std::vector<std::pair<int, int>> pairs = crossing_pairs(m);
  std::vector<int> parent(m.positions.size());
  for (std::size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<int>(v);
  for (const auto& [f, g] : pairs)
    for (const int t : {f, g})
      for (const int c : m.triangles[t])
        parent[find_root(parent, c)] = find_root(parent, m.triangles[f][0]);
  std::vector<std::vector<std::pair<int, int>>> places;
  std::vector<int> place_of(m.positions.size(), -1);
  for (const auto& p : pairs) {
    int& k = place_of[find_root(parent, m.triangles[p.first][0])];
    if (k < 0) k = static_cast<int>(places.size()), places.emplace_back();
    places[k].push_back(p);
  }
  return places;
}

}  // namespace

namespace {

// A torus whose tube is three edges round, one vertex of its thinnest ring pushed through
// the tube's far side.
TriangleSoup folded_torus() {
  TriangleSoup soup = refine::testing::three_edge_torus(24, 1.5, 1.0);
  const Vec3 centre = (soup.positions[0] + soup.positions[1] + soup.positions[2]) / 3.0;
  soup.positions[0] = centre + (centre - soup.positions[0]) * 1.5;
  return soup;
}

// A closed tube three edges round, `rings` rings 1 mm apart along z (radius 1), each end
// closed by an apex, and one vertex of the middle ring pushed through the far side: a neck
// whose ends are joined only through it, each end more triangles than any cut takes.
TriangleSoup folded_neck(int rings) {
  TriangleSoup soup;
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < 3; ++k) {
      const double a = 2 * M_PI * (k + 0.5 * (r % 2)) / 3;
      soup.positions.push_back({std::cos(a), std::sin(a), static_cast<double>(r)});
    }
  const int low = static_cast<int>(soup.positions.size());
  soup.positions.push_back({0, 0, -1});
  soup.positions.push_back({0, 0, static_cast<double>(rings)});
  const auto at = [](int r, int k) { return 3 * r + (k % 3); };
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < 3; ++k) {
      // Odd rings are turned by a third of a turn's half: each quad's diagonal alternates.
      const int a = at(r, k), b = at(r, k + 1), c = at(r + 1, k), d = at(r + 1, k + 1);
      if (r % 2 == 0) {
        soup.triangles.push_back({a, b, c});
        soup.triangles.push_back({b, d, c});
      } else {
        soup.triangles.push_back({a, b, d});
        soup.triangles.push_back({a, d, c});
      }
    }
  for (int k = 0; k < 3; ++k) {
    soup.triangles.push_back({low, at(0, k + 1), at(0, k)});
    soup.triangles.push_back({low + 1, at(rings - 1, k), at(rings - 1, k + 1)});
  }
  const int v = at(rings / 2, 0);
  const Vec3 centre{0, 0, soup.positions[v][2]};
  soup.positions[v] = centre + (centre - soup.positions[v]) * 1.5;
  return soup;
}

}  // namespace

TEST(DiskExcision, FoldsAreCutOutAndTheSurfaceStaysTheSame) {
  for (const bool two : {false, true}) {
    SCOPED_TRACE(two);
    TriangleSoup soup = folded_sphere(two);
    const TriangleSoup before = soup;
    const Places places = by_vertex_place(soup);
    ASSERT_EQ(static_cast<int>(places.size()), two ? 2 : 1);
    std::vector<char> on_cap(soup.positions.size(), 0);
    const DiskExcisionStats s = excise_crossing_disks(soup, on_cap, places, 4, false);
    EXPECT_EQ(s.places, two ? 2 : 1);
    EXPECT_EQ(s.cut, s.places);
    EXPECT_GT(s.removed_triangles, 0);
    EXPECT_EQ(static_cast<int>(soup.triangles.size()),
              static_cast<int>(before.triangles.size()) - s.removed_triangles + s.added_triangles);
    refine::testing::expect_closed_uncrossed(soup, two ? 2 : 1, 0);
    EXPECT_EQ(on_cap.size(), soup.positions.size());
    // The vertices kept are where they were: the cut moves nothing.
    int kept = 0;
    for (const Vec3& p : soup.positions)
      kept +=
          std::find(before.positions.begin(), before.positions.end(), p) != before.positions.end();
    EXPECT_GT(kept, static_cast<int>(before.positions.size()) - (two ? 120 : 60));
  }
}

TEST(DiskExcision, ACutAroundATubeIsNoDiskAndIsNotMade) {
  // A torus whose tube is three edges round, one vertex of its thinnest ring pushed through
  // the tube's far side: every cut around the crossing is a band around the tube (two rims),
  // which a patch per rim would sever.
  TriangleSoup soup = folded_torus();
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.places, 1);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.not_disks + s.rim_not_simple + s.too_large, 1);
  EXPECT_EQ(soup.positions, before.positions);
  EXPECT_EQ(soup.triangles, before.triangles);
  EXPECT_EQ(summarize_topology(soup).genus, 1);
}

TEST(DiskExcision, ACutThatWouldReachAHoleIsNotMade) {
  // The fold's own fan opened: every cut of it runs into the hole, which the patch would
  // close with it (a hole left open by the repair is the hole filler's to judge).
  TriangleSoup soup = folded_sphere(false);
  const auto at0 =
      std::find_if(soup.triangles.begin(), soup.triangles.end(),
                   [](const Triangle& t) { return t[0] == 0 || t[1] == 0 || t[2] == 0; });
  ASSERT_NE(at0, soup.triangles.end());
  soup.triangles.erase(at0);
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.at_hole, 1);
  EXPECT_EQ(soup.triangles, before.triangles);
  EXPECT_EQ(boundary_loops(soup).size(), 1u);
}

TEST(DiskExcision, NoCutTouchesAScanCap) {
  // The hole filler lays caps in the scan's border planes; a patch of the local cut would not.
  TriangleSoup soup = folded_sphere(false);
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, false, {0});
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.at_hole, 1);
  EXPECT_EQ(soup.triangles, before.triangles);
}

TEST(DiskExcision, ARimThroughAVertexOfAHoleIsCut) {
  // A triangle that shares only a vertex with the fold's fan removed: the cut of the fan alone
  // has that vertex on its rim, and it stays one fan, the hole as it was.
  TriangleSoup soup = folded_sphere(false);
  const auto has = [](const Triangle& t, int v) { return t[0] == v || t[1] == v || t[2] == v; };
  std::vector<Triangle> fan;
  for (const Triangle& t : soup.triangles)
    if (has(t, 0)) fan.push_back(t);
  const int r = fan[0][0] == 0 ? fan[0][1] : fan[0][0];
  const auto shares_an_edge = [&](const Triangle& t) {
    for (const Triangle& f : fan)
      if ((has(f, t[0]) + has(f, t[1]) + has(f, t[2])) >= 2) return true;
    return false;
  };
  const auto gone =
      std::find_if(soup.triangles.begin(), soup.triangles.end(),
                   [&](const Triangle& t) { return has(t, r) && !shares_an_edge(t); });
  ASSERT_NE(gone, soup.triangles.end());
  soup.triangles.erase(gone);
  const std::vector<std::vector<int>> loops = boundary_loops(soup);
  ASSERT_EQ(loops.size(), 1u);
  std::vector<Vec3> hole;
  for (const int v : loops[0]) hole.push_back(soup.positions[v]);
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.cut, 1);
  EXPECT_EQ(crossing_pairs(soup).size(), 0u);
  EXPECT_NO_THROW(validate_mesh(soup, "cut"));
  const std::vector<std::vector<int>> after = boundary_loops(soup);
  ASSERT_EQ(after.size(), 1u);
  std::vector<Vec3> hole_after;
  for (const int v : after[0]) hole_after.push_back(soup.positions[v]);
  // The same corners in the same order, from wherever the loop starts now.
  ASSERT_EQ(hole_after.size(), hole.size());
  const auto start = std::find(hole_after.begin(), hole_after.end(), hole[0]);
  ASSERT_NE(start, hole_after.end());
  std::rotate(hole_after.begin(), start, hole_after.end());
  EXPECT_EQ(hole_after, hole);
}

TEST(DiskExcision, ASmallComponentIsNotCutAway) {
  // A ball of 80 triangles half through a sphere: any cut of its crossing band with a ring
  // takes most of it.
  TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 2);
  append(soup, refine::testing::sphere_soup({10, 0, 0}, 2, 1));
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.too_large, 1);
  EXPECT_EQ(soup.triangles, before.triangles);
}

TEST(DiskExcision, AHandleTheMeshCrossesItselfThroughIsCutWhereHandlesMayBeCut) {
  TriangleSoup soup = folded_torus();
  ASSERT_EQ(summarize_topology(soup).genus, 1);
  const DiskExcisionStats s = cut_as_one_place(soup, true);
  EXPECT_EQ(s.cut, 1);
  EXPECT_EQ(s.handles_cut, 1);
  refine::testing::expect_closed_uncrossed(soup, 1, 0);
}

TEST(DiskExcision, ANeckIsNeverCut) {
  TriangleSoup soup = folded_neck(1600);
  ASSERT_NO_THROW(validate_mesh(soup, "neck"));
  ASSERT_EQ(summarize_topology(soup).genus, 0);
  ASSERT_GT(crossing_pairs(soup).size(), 0u);
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, true);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.not_disks, 1);  // a band whose ends the rest does not join
  EXPECT_EQ(s.handles_cut, 0);
  EXPECT_EQ(soup.triangles, before.triangles);
}

TEST(DiskExcision, TheSmallerCapARimEnclosesIsTakenIn) {
  // A ball with less than a quarter of it inside a sphere: each surface's crossing band is an
  // annulus, and the region its inner rim encloses (the ball's inner cap, the sphere's patch
  // inside the ball) joins the cut, which is then two disks.
  TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 3);
  append(soup, refine::testing::sphere_soup({12, 0, 0}, 3, 4));
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.cut, 1);
  refine::testing::expect_closed_uncrossed(soup, 2, 0);
}

TEST(DiskExcision, NoPatchThatWouldCrossTheMeshIsMade) {
  // The fold of FoldsAreCutOut with a thin closed needle inside the sphere along the folded
  // vertex's axis, from above its ring's plane to 4.5 mm deep: every patch over the fold's
  // rim, at any ring count, would pass through it.
  TriangleSoup soup = folded_sphere(false);
  const Vec3 centre{2, -1, 3};
  const Vec3 axis = (soup.positions[0] - centre) / -norm(soup.positions[0] - centre);
  Vec3 side = cross(axis, Vec3{0, 0, 1});
  side = side / norm(side);
  const Vec3 up = cross(axis, side);
  const Vec3 base = centre + axis * 5.5;
  append(soup, {{centre + axis * 9.98, base + side * 0.15, base - side * 0.08 + up * 0.13,
                 base - side * 0.08 - up * 0.13},
                {{0, 1, 2}, {0, 2, 3}, {0, 3, 1}, {1, 3, 2}}});
  ASSERT_NO_THROW(validate_mesh(soup, "folded sphere and needle"));
  const TriangleSoup before = soup;
  const DiskExcisionStats s = cut_as_one_place(soup, false);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.crossing, 1);
  EXPECT_EQ(soup.triangles, before.triangles);
  // The needle alone stops it: the same place without it is cut.
  TriangleSoup alone = folded_sphere(false);
  EXPECT_EQ(cut_as_one_place(alone, false).cut, 1);
}
