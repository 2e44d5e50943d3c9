// Untangling an input that crosses itself (untangle.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "refine/mesh/crossing_excision.h"
#include "refine/mesh/hole_filling.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/untangle.h"
#include "test_support.h"

using namespace refine;

namespace {

// A sphere with one vertex pushed through the opposite side (to 1.1 times its antipode): its
// triangles pierce the far side.
Mesh folded_sphere() {
  Mesh m = Mesh::from_soup(refine::testing::sphere_soup({0, 0, 0}, 10, 3), "sphere");
  m.set_position(0, m.position(0) * -1.1);
  return m;
}

// A tetrahedron through the surface of a sphere of radius 10 about the origin at `direction`
// (a unit vector): two corners 1.5 mm outside, two inside, so that every one of its faces
// crosses the sphere and any cut of the crossings takes the whole component.
TriangleSoup tetrahedron_through_sphere(const Vec3& direction) {
  Vec3 t1 = cross(direction, Vec3{0, 0, 1});
  if (norm(t1) < 0.5) t1 = cross(direction, Vec3{1, 0, 0});
  t1 = t1 / norm(t1);
  const Vec3 t2 = cross(direction, t1);
  return {
      {direction * 11.5 + t1, direction * 11.5 - t1, direction * 8.5 + t2, direction * 8.5 - t2},
      {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}}};
}

}  // namespace

TEST(Untangle, AVertexPushedThroughTheFarSideComesBackWithinTheAllowedMove) {
  Mesh m = folded_sphere();
  const std::vector<Vec3> start = m.positions();
  const int before = count_self_intersections(m);
  ASSERT_GT(before, 0);
  const UntangleStats s = untangle(m, 5.0, 2, crossing_pairs(m.to_soup()));
  EXPECT_EQ(s.before, before);
  EXPECT_EQ(s.after, 0);
  EXPECT_EQ(count_self_intersections(m), 0);
  EXPECT_GT(s.moved_vertices, 0);
  for (std::size_t v = 0; v < start.size(); ++v)
    EXPECT_LE(norm(m.position(v) - start[v]), 5.0 + 1e-9);
  EXPECT_NO_THROW(validate_mesh(m, "untangled"));
  // The same with one thread.
  Mesh one = folded_sphere();
  untangle(one, 5.0, 1, crossing_pairs(one.to_soup()));
  for (std::size_t v = 0; v < start.size(); ++v) EXPECT_EQ(one.position(v), m.position(v));
}

TEST(Untangle, NoVertexMovesFartherThanAllowed) {
  Mesh m = folded_sphere();
  const std::vector<Vec3> start = m.positions();
  const UntangleStats s = untangle(m, 0.05, 2, crossing_pairs(m.to_soup()));
  EXPECT_GT(s.after, 0);  // too little room to come back through the sphere
  EXPECT_LE(s.after, s.before);
  // The count kept step to step (only moved triangles re-tested) is the whole mesh's.
  EXPECT_EQ(s.after, count_self_intersections(m));
  for (std::size_t v = 0; v < start.size(); ++v)
    EXPECT_LE(norm(m.position(v) - start[v]), 0.05 + 1e-9);
}

TEST(Untangle, AMeshThatDoesNotCrossItselfIsLeftAlone) {
  Mesh m = Mesh::from_soup(refine::testing::sphere_soup({1, 2, 3}, 10, 3), "sphere");
  const std::vector<Vec3> start = m.positions();
  const UntangleStats s = untangle(m, 5.0, 2, crossing_pairs(m.to_soup()));
  EXPECT_EQ(s.before, 0);
  EXPECT_EQ(s.moved_vertices, 0);
  for (std::size_t v = 0; v < start.size(); ++v) EXPECT_EQ(m.position(v), start[v]);
}

TEST(Untangle, CrossingsLeftAreCutOutAndTheHolesFilledAgain) {
  // One vertex of a closed sphere pushed through the far side: its fan crosses the triangles
  // there, and no ring-centroid step short of D undoes that.
  TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 2);
  soup.positions[0] = soup.positions[0] * -1.3;
  const int before = static_cast<int>(crossing_pairs(soup).size());
  ASSERT_GT(before, 0);
  std::vector<char> on_cap(soup.positions.size(), 0);
  const ExcisionStats x = excise_crossings(soup, on_cap, {});
  EXPECT_TRUE(x.applied);
  EXPECT_EQ(x.before, before);
  EXPECT_EQ(x.after, 0);
  EXPECT_EQ(crossing_pairs(soup).size(), 0u);
  EXPECT_GT(x.removed_triangles, 0);
  EXPECT_NO_THROW(validate_mesh(soup, "excised"));
  EXPECT_TRUE(boundary_loops(soup).empty());  // closed again
  EXPECT_EQ(on_cap.size(), soup.positions.size());
  const Mesh m = Mesh::from_soup(soup, "excised");
  EXPECT_EQ(summarize_topology(m).genus, 0);
}

TEST(Untangle, AnExcisionThatWouldChangeTheTopologyIsNotMade) {
  // A tetrahedron through a sphere (every face of it crosses the sphere, so every cut would
  // remove a component), and a small ball half through it (a cut of its crossing band alone
  // would leave it a stump, the cap beyond the band cut with it: more than half of it). The
  // mesh stays as it was.
  for (const bool ball : {false, true}) {
    SCOPED_TRACE(ball);
    TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 2);
    append(soup, ball ? refine::testing::sphere_soup({10, 0, 0}, 2, 0)
                      : tetrahedron_through_sphere({1, 0, 0}));
    const TriangleSoup before = soup;
    ASSERT_GT(crossing_pairs(soup).size(), 0u);
    std::vector<char> on_cap(soup.positions.size(), 0);
    const ExcisionStats x = excise_crossings(soup, on_cap, {});
    EXPECT_FALSE(x.applied);
    EXPECT_EQ(x.after, x.before);
    EXPECT_EQ(soup.positions, before.positions);
    EXPECT_EQ(soup.triangles, before.triangles);
    EXPECT_EQ(on_cap.size(), before.positions.size());
  }
}

TEST(Untangle, EachPlaceIsCutOnItsOwnWhereTheCutOfAllFailsItsChecks) {
  // A vertex pushed through the far side (a cut mends it) and, a quarter turn away, a
  // tetrahedron through the sphere (a cut would remove it): the fold is cut out, the
  // tetrahedron stays, its crossings with it. The folded vertex is flagged as on a scan cap,
  // so that the local cuts (disk_excision.h) leave the fold to the whole-mesh cuts.
  TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 2);
  const Vec3 pole = soup.positions[0] / norm(soup.positions[0]);
  Vec3 side = cross(pole, Vec3{0, 0, 1});
  if (norm(side) < 0.5) side = cross(pole, Vec3{1, 0, 0});
  const TriangleSoup tetrahedron = tetrahedron_through_sphere(side / norm(side));
  append(soup, tetrahedron);
  const int tetrahedron_crossings = static_cast<int>(crossing_pairs(soup).size());
  ASSERT_GT(tetrahedron_crossings, 0);
  soup.positions[0] = soup.positions[0] * -1.3;
  const int before = static_cast<int>(crossing_pairs(soup).size());
  ASSERT_GT(before, tetrahedron_crossings);
  std::vector<char> on_cap(soup.positions.size(), 0);
  on_cap[0] = 1;
  const ExcisionStats x = excise_crossings(soup, on_cap, {});
  EXPECT_EQ(x.disks.cut, 0);
  EXPECT_TRUE(x.applied);
  EXPECT_EQ(x.before, before);
  EXPECT_EQ(x.after, tetrahedron_crossings);
  EXPECT_EQ(static_cast<int>(crossing_pairs(soup).size()), tetrahedron_crossings);
  EXPECT_EQ(x.handles_cut, 0);
  EXPECT_NO_THROW(validate_mesh(soup, "excised"));
  EXPECT_TRUE(boundary_loops(soup).empty());
  const TopologySummary t = summarize_topology(soup);
  EXPECT_EQ(t.components, 2);
  EXPECT_EQ(t.genus, 0);
  int kept = 0;  // the tetrahedron is untouched
  for (const Vec3& p : tetrahedron.positions)
    kept += std::count(soup.positions.begin(), soup.positions.end(), p) == 1;
  EXPECT_EQ(kept, 4);
}

TEST(Untangle, AHandleTheMeshCrossesItselfThroughIsCutOnlyWhereHandlesMayBeCut) {
  // A torus whose tube is three edges round: one vertex of its thinnest ring pushed through
  // the tube's far side. Every cut around the crossing severs the tube.
  auto folded_torus = [] {
    TriangleSoup s = refine::testing::three_edge_torus(24, 1.5, 1.0);
    const Vec3 centre = (s.positions[0] + s.positions[1] + s.positions[2]) / 3.0;
    s.positions[0] = centre + (centre - s.positions[0]) * 1.5;
    return s;
  };
  TriangleSoup kept = folded_torus();
  const TriangleSoup before = kept;
  ASSERT_GT(crossing_pairs(kept).size(), 0u);
  std::vector<char> on_cap(kept.positions.size(), 0);
  const ExcisionStats refused = excise_crossings(kept, on_cap, {}, false);
  EXPECT_FALSE(refused.applied);
  EXPECT_EQ(kept.triangles, before.triangles);

  TriangleSoup cut = folded_torus();
  on_cap.assign(cut.positions.size(), 0);
  const ExcisionStats x = excise_crossings(cut, on_cap, {}, true);
  EXPECT_TRUE(x.applied);
  EXPECT_EQ(x.after, 0);
  EXPECT_EQ(x.handles_cut, 1);
  refine::testing::expect_closed_uncrossed(cut, 1, 0);
}

TEST(Untangle, WhatTheLocalCutsLeaveIsCountedAfresh) {
  // (Found by a fresh review.) A sphere with one vertex pushed through the far side, a
  // neighbour of it pushed out past the other side, and one of the far triangles the fold
  // crosses removed: the place touches that hole, so no cut of it is made, but a pair cut
  // alone removes every crossing. The triangles are then numbered afresh: the whole-mesh cuts
  // must not take the old pair numbers (they once cut 313 triangles elsewhere).
  TriangleSoup soup = refine::testing::sphere_soup({0, 0, 0}, 10, 4);
  const int a = 0;
  int b = -1;
  for (const Triangle& t : soup.triangles)
    if (t[0] == a || t[1] == a || t[2] == a) {
      b = t[0] == a ? t[1] : t[0];
      break;
    }
  const Vec3 da = soup.positions[a] / norm(soup.positions[a]);
  Vec3 perp = cross(da, Vec3{0, 0, 1});
  if (norm(perp) < 0.5) perp = cross(da, Vec3{1, 0, 0});
  perp = perp / norm(perp);
  soup.positions[a] = da * -13.0;
  soup.positions[b] = (da * -std::cos(0.5) + perp * std::sin(0.5)) * 13.0;
  soup.triangles.erase(soup.triangles.begin() + 2560);
  ASSERT_GT(crossing_pairs(soup).size(), 0u);
  std::vector<char> on_cap(soup.positions.size(), 0);
  const ExcisionStats x = excise_crossings(soup, on_cap, {});
  ASSERT_TRUE(x.applied);
  EXPECT_EQ(x.disks.cut, 0);
  EXPECT_GT(x.disks.pairs_cut_alone, 0);
  EXPECT_EQ(x.after, static_cast<int>(crossing_pairs(soup).size()));
  EXPECT_EQ(x.after, 0);
  // Nothing but the local cuts was needed.
  EXPECT_EQ(x.removed_triangles, x.disks.removed_triangles);
  EXPECT_EQ(x.added_triangles, x.disks.added_triangles);
  EXPECT_NO_THROW(validate_mesh(soup, "excised"));
  EXPECT_EQ(boundary_loops(soup).size(), 1u);
}
