// Hole filling (hole_filling.h): holes closed near the surface, caps in the scan's border
// planes where the scan cuts the object, caps with holes, caps around a box edge, and patches
// that would cross the mesh left out, or made after widening the hole (hole_widening.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/hole_patch.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/mesh/topology.h"
#include "refine/ops/smoothing.h"
#include "refine/phantom/phantom.h"
#include "refine/volume/volume.h"
#include "test_support.h"

using namespace refine;

namespace {

TriangleSoup sphere(const Vec3& centre, double radius, int subdivisions = 3) {
  return refine::testing::sphere_soup(centre, radius, subdivisions);
}

// The triangles all of whose corners `keep` accepts, without the vertices left unused.
TriangleSoup only(const TriangleSoup& m, const std::function<bool(const Vec3&)>& keep) {
  TriangleSoup out{m.positions, {}};
  for (const Triangle& t : m.triangles)
    if (keep(m.positions[t[0]]) && keep(m.positions[t[1]]) && keep(m.positions[t[2]]))
      out.triangles.push_back(t);
  remove_unreferenced_vertices(out);
  return out;
}

// What of m the scan holds from its first slice on.
TriangleSoup cut_by_first_slice(const TriangleSoup& m, const Volume& v) {
  return only(m, [&](const Vec3& p) { return v.world_to_index(p).z >= 0; });
}

// A grid 40 x 40 x 24 at 0.8 x 0.9 x 1.5 mm, turned 30 degrees about z, off the origin.
Volume scan() {
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  return Volume({40, 40, 24}, {0.8, 0.9, 1.5}, {-12, 7, 3},
                Mat3{{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}});
}

double mean_edge(const TriangleSoup& m, std::size_t from_triangle = 0) {
  double sum = 0;
  int n = 0;
  for (std::size_t f = from_triangle; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c, ++n)
      sum += norm(m.positions[m.triangles[f][(c + 1) % 3]] - m.positions[m.triangles[f][c]]);
  return sum / n;
}

// One closed 2-manifold of genus 0 that does not cross itself.
void expect_closed_sphere(const TriangleSoup& m) {
  const TopologySummary t = summarize_topology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, 0);
  EXPECT_NO_THROW(validate_mesh(m, "filled"));
  EXPECT_EQ(count_self_intersections(m), 0);
}

bool is_cap_offset(double beyond) {
  return std::abs(beyond - 0.5) < 1e-6 || std::abs(beyond - 1) < 1e-6 ||
         std::abs(beyond - 2) < 1e-6;
}

}  // namespace

TEST(HoleFilling, HolesInASphereCloseNearItAtItsEdgeLength) {
  const double r = 10;
  TriangleSoup m = only(sphere({0, 0, 0}, r), [](const Vec3& p) { return p.z < 8 && p.x < 8.5; });
  const std::size_t vertices = m.positions.size(), triangles = m.triangles.size();
  ASSERT_EQ(boundary_loops(m).size(), 2u);
  const HoleFillStats s = fill_holes(m, {});
  EXPECT_EQ(s.filled, 2);
  EXPECT_EQ(s.capped, 0);
  EXPECT_EQ(s.left_open, 0);
  EXPECT_GT(s.added_vertices, 5);
  expect_closed_sphere(m);
  // The patches span the holes' rims (z = 8, x = 8.5: at most 2 mm inside the sphere) and
  // are refined to about the mesh's edge length.
  for (std::size_t v = vertices; v < m.positions.size(); ++v) {
    EXPECT_LT(norm(m.positions[v]), r + 1e-9);
    EXPECT_GT(norm(m.positions[v]), r - 2.2);
  }
  const double patch_edge = mean_edge(m, triangles), mesh_edge = mean_edge(m);
  EXPECT_GT(patch_edge, 0.6 * mesh_edge);
  EXPECT_LT(patch_edge, 1.4 * mesh_edge);
  EXPECT_TRUE(s.cap_vertices.empty());
}

TEST(HoleFilling, ObjectCutByTheScanGetsACapInTheBorderPlane) {
  const Volume v = scan();
  // A ball around voxel (20, 20, 3): the scan's first slice cuts it.
  const Vec3 centre = v.index_to_world({20, 20, 3});
  TriangleSoup m = cut_by_first_slice(sphere(centre, 9), v);
  const std::size_t vertices = m.positions.size();
  ASSERT_EQ(boundary_loops(m).size(), 1u);
  // Without the scan the same hole is filled, but not as a cap.
  TriangleSoup plain = m;
  EXPECT_EQ(fill_holes(plain, {}).capped, 0);
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.filled, 1);
  EXPECT_EQ(s.capped, 1);
  ASSERT_FALSE(s.cap_vertices.empty());
  EXPECT_TRUE(summarize_topology(m).closed());
  EXPECT_EQ(summarize_topology(m).genus, 0);
  EXPECT_NO_THROW(validate_mesh(m, "capped ball"));
  EXPECT_EQ(count_self_intersections(m), 0);
  // Every cap vertex lies in a plane of the border (half a voxel, one or two beyond the
  // centres of the first slice), in world space through the turned, anisotropic grid.
  for (int c : s.cap_vertices) {
    EXPECT_GE(c, static_cast<int>(vertices));
    const double z = v.world_to_index(m.positions[c]).z;
    EXPECT_TRUE(is_cap_offset(-z)) << "cap vertex at index z " << z;
  }
  EXPECT_EQ(static_cast<int>(s.cap_vertices.size()), s.added_vertices);
  // Smoothing keeps the cap in its plane.
  Mesh h = Mesh::from_soup(m, "capped ball");
  for (int c : s.cap_vertices) h.set_on_scan_cap(VertexHandle(c), true);
  const double plane = v.world_to_index(m.positions[s.cap_vertices[0]]).z;
  for (int step = 0; step < 3; ++step) smooth(h, {});
  double moved = 0;
  for (int c : s.cap_vertices) {
    EXPECT_NEAR(v.world_to_index(h.position(c)).z, plane, 1e-9);
    moved = std::max(moved, norm(h.position(c) - m.positions[c]));
  }
  EXPECT_GT(moved, 0.01);  // they do move, within the plane
}

TEST(HoleFilling, ACapThatWouldCrossTheMeshIsNotMadeAndItsHoleIsCountedOpen) {
  const Volume v = scan();
  // The cut ball of ObjectCutByTheScanGetsACapInTheBorderPlane, and a small ball across the
  // planes its caps would lie in (half a voxel to two voxels beyond the first slice).
  const Vec3 centre = v.index_to_world({20, 20, 3});
  TriangleSoup m = cut_by_first_slice(sphere(centre, 9), v);
  append(m, sphere(v.index_to_world({20, 20, -1.25}), 2, 2));
  ASSERT_EQ(count_self_intersections(m), 0);
  const std::size_t triangles = m.triangles.size();
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.filled, 0);
  EXPECT_EQ(s.capped, 0);
  EXPECT_EQ(s.left_open, 1);
  EXPECT_EQ(s.widened, 0);
  EXPECT_EQ(m.triangles.size(), triangles);
}

TEST(HoleFilling, CutTubeGetsARingShapedCap) {
  const Volume v({40, 40, 30}, {1, 1, 1}, {0, 0, 0}, identity3());
  // A thick-walled tube (radii 4 and 9 about x = y = 20) from the scan's first slice up to
  // z = 12, closed at the top: the cut shows a ring, an outer loop and a hole in it.
  const int n = 32, rows = 7;
  TriangleSoup m;
  auto ring = [&](double radius, double z) {
    const int base = static_cast<int>(m.positions.size());
    for (int i = 0; i < n; ++i)
      m.positions.push_back(
          {20 + radius * std::cos(2 * M_PI * i / n), 20 + radius * std::sin(2 * M_PI * i / n), z});
    return base;
  };
  std::vector<int> outer, inner;
  for (int r = 0; r < rows; ++r) outer.push_back(ring(9, 2.0 * r));
  for (int r = 0; r < rows; ++r) inner.push_back(ring(4, 2.0 * r));
  const int top = ring(6.5, 12);
  auto band = [&](int lower, int upper) {  // counter-clockwise seen from the side it faces
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      m.triangles.push_back({lower + i, lower + j, upper + j});
      m.triangles.push_back({lower + i, upper + j, upper + i});
    }
  };
  for (int r = 0; r + 1 < rows; ++r) band(outer[r], outer[r + 1]);  // outer wall, facing out
  band(outer[rows - 1], top);
  band(top, inner[rows - 1]);  // the rim, then the inner wall facing the axis
  for (int r = rows - 1; r > 0; --r) band(inner[r], inner[r - 1]);
  RepairParams p;
  p.fill_holes = true;
  p.holes = {&v, 3.0, {}};
  const RepairStats s = repair_mesh(m, p, "tube");
  EXPECT_EQ(s.holes.filled, 2);
  EXPECT_EQ(s.holes.capped, 2);
  EXPECT_EQ(s.holes.left_open, 0);  // the ring's cap made, its lid not counted
  const TopologySummary t = summarize_topology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.genus, 1);  // a solid ring: the cap has the tube's bore as its hole
  EXPECT_EQ(count_self_intersections(m), 0);
  for (int c : s.holes.cap_vertices) {
    const Vec3 q = v.world_to_index(m.positions[c]);
    const double radius = std::hypot(q.x - 20, q.y - 20);
    EXPECT_GT(radius, 4 - 1e-6);
    EXPECT_LT(radius, 9 + 1e-6);
  }
}

// A small ball inside a large one, both cut by the scan's first slice: the small one's loop
// lies inside the large one's on the same face but runs its way round (an island, another
// object's cut, not a hole in this one's cap), so no ring-shaped cap fits. The small ball gets
// its cap, and the large one a lid over it in another plane (they would overlap in one).
TEST(HoleFilling, AnIslandInACutGetsItsOwnCapAndTheOuterLoopALidOverIt) {
  const Volume v = scan();
  const Vec3 centre = v.index_to_world({20, 20, 3});
  TriangleSoup m = cut_by_first_slice(sphere(centre, 9), v);
  append(m, cut_by_first_slice(sphere(v.index_to_world({20, 20, 0.6}), 2.5, 3), v));
  ASSERT_EQ(boundary_loops(m).size(), 2u);
  ASSERT_EQ(count_self_intersections(m), 0);
  const std::size_t vertices = m.positions.size();
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.filled, 2);
  EXPECT_EQ(s.capped, 2);
  EXPECT_EQ(s.left_open, 0);
  const TopologySummary t = summarize_topology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.components, 2);
  EXPECT_EQ(t.genus, 0);
  EXPECT_NO_THROW(validate_mesh(m, "island and lid"));
  EXPECT_EQ(count_self_intersections(m), 0);
  // The cap vertices lie in two planes: the lid's alone beyond the island's radius of the
  // axis, and the island's cap, in another, within it.
  std::map<long, int> inner, outer;
  for (int c : s.cap_vertices) {
    ASSERT_GE(c, static_cast<int>(vertices));
    const Vec3 q = v.world_to_index(m.positions[c]);
    EXPECT_TRUE(is_cap_offset(-q.z)) << "cap vertex at index z " << q.z;
    const Vec3 w = m.positions[c] - v.index_to_world({20, 20, q.z});
    ++(norm(w) > 2.6 ? outer : inner)[std::lround(-4 * q.z)];
  }
  ASSERT_EQ(outer.size(), 1u);
  inner.erase(outer.begin()->first);
  EXPECT_EQ(inner.size(), 1u);
}

TEST(HoleFilling, CapFollowsTheBorderAroundAnEdgeOfTheBox) {
  const Volume v({30, 30, 30}, {1, 1, 1}, {5, -3, 2}, identity3());
  // A ball around voxel (2, 15, 2): the faces x = 0 and z = 0 both cut it, one loop over both.
  TriangleSoup m = only(sphere(v.index_to_world({2, 15, 2}), 8), [&](const Vec3& p) {
    const Vec3 q = v.world_to_index(p);
    return q.x >= 0 && q.z >= 0;
  });
  ASSERT_EQ(boundary_loops(m).size(), 1u);
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.capped, 1);
  EXPECT_TRUE(summarize_topology(m).closed());
  EXPECT_EQ(summarize_topology(m).genus, 0);
  EXPECT_NO_THROW(validate_mesh(m, "ball in a corner"));
  EXPECT_EQ(count_self_intersections(m), 0);
  int on_x = 0, on_z = 0;
  for (int c : s.cap_vertices) {
    const Vec3 q = v.world_to_index(m.positions[c]);
    EXPECT_TRUE(is_cap_offset(-q.x) || is_cap_offset(-q.z)) << q.x << " " << q.z;
    on_x += is_cap_offset(-q.x);
    on_z += is_cap_offset(-q.z);
  }
  EXPECT_GT(on_x, 0);
  EXPECT_GT(on_z, 0);
}

TEST(HoleFilling, PatchThatWouldCrossTheMeshIsNotMade) {
  // A sphere open at z > 8, and a ball where the patch would lie, down to z = 3: also in the
  // way of a patch of the hole widened by two rings.
  TriangleSoup m = only(sphere({0, 0, 0}, 10), [](const Vec3& p) { return p.z < 8; });
  append(m, sphere({0, 0, 7}, 4, 2));
  const std::size_t triangles = m.triangles.size();
  const HoleFillStats s = fill_holes(m, {});
  EXPECT_EQ(s.filled, 0);
  EXPECT_EQ(s.left_open, 1);
  EXPECT_EQ(s.widened, 0);
  EXPECT_EQ(m.triangles.size(), triangles);
  EXPECT_FALSE(summarize_topology(m).closed());
}

TEST(HoleFilling, RepairTurnsAClosedComponentOutward) {
  // An open hemisphere-like shell whose first triangle faces inward: once filled, it is closed
  // and faces outward (positive volume).
  TriangleSoup m = only(sphere({0, 0, 0}, 10), [](const Vec3& p) { return p.z < 8; });
  for (Triangle& t : m.triangles) std::swap(t[1], t[2]);
  RepairParams p;
  p.fill_holes = true;
  const RepairStats s = repair_mesh(m, p, "inward");
  EXPECT_EQ(s.holes.filled, 1);
  EXPECT_EQ(s.reversed_components, 1);
  double volume6 = 0;
  for (const Triangle& t : m.triangles)
    volume6 += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
  EXPECT_GT(volume6, 0);
}

TEST(HoleFilling, HoleNearTheBorderOfAnObjectTheScanHoldsWholeIsNoCap) {
  const Volume v({40, 40, 40}, {1, 1, 1}, {0, 0, 0}, identity3());
  // A ball whose top is 1.1 mm under the last slice, with a hole at its top: the hole's rim is
  // within D of the border, but no part of it lies on the border.
  TriangleSoup m = only(sphere({20, 20, 29}, 8.9), [](const Vec3& p) { return p.z < 36.5; });
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.filled, 1);
  EXPECT_EQ(s.capped, 0);
  EXPECT_TRUE(s.cap_vertices.empty());
  for (const Vec3& p : m.positions) EXPECT_LT(p.z, 37.95);  // no chimney up to the border
}

TEST(HoleFilling, LongLoopsAreCutAndTheirPatchesStayBounded) {
  const Volume v({60, 60, 40}, {1, 1, 1}, {0, 0, 0}, identity3());
  // A tube of 600 edges around, from the scan's first slice to z = 20, open at both ends: the
  // programme's loops are cut at 120 corners, and the patches' new vertices are bounded.
  const int n = 600, rows = 8;
  TriangleSoup m;
  for (int r = 0; r < rows; ++r)
    for (int i = 0; i < n; ++i)
      m.positions.push_back({30 + 25 * std::cos(2 * M_PI * i / n),
                             30 + 25 * std::sin(2 * M_PI * i / n), 20.0 * r / (rows - 1)});
  for (int r = 0; r + 1 < rows; ++r)
    for (int i = 0; i < n; ++i) {
      const int a = r * n + i, b = r * n + (i + 1) % n;
      m.triangles.push_back({a, b, b + n});
      m.triangles.push_back({a, b + n, a + n});
    }
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.filled, 2);
  EXPECT_EQ(s.capped, 1);
  EXPECT_LE(s.added_vertices, 2 * 4 * n + 2 * n);  // four per corner, and the cap's collar
  EXPECT_TRUE(summarize_topology(m).closed());
  EXPECT_NO_THROW(validate_mesh(m, "long tube"));
  EXPECT_EQ(count_self_intersections(m), 0);
}

namespace {

// A sphere open at z > 8 with one vertex next to its hole's rim lifted over the hole's middle:
// its triangles fold over the hole, so that every patch of the hole crosses them. The hole's
// loop goes to `rim_vertices`, the lifted vertex to `lifted_vertex`.
TriangleSoup sphere_with_folded_rim(std::vector<int>* rim_vertices = nullptr,
                                    int* lifted_vertex = nullptr) {
  TriangleSoup m = only(sphere({0, 0, 0}, 10), [](const Vec3& p) { return p.z < 8; });
  const std::vector<std::vector<int>> loops = boundary_loops(m);
  std::vector<char> on_loop(m.positions.size(), 0);
  for (const int v : loops.at(0)) on_loop[v] = 1;
  int lifted = -1;
  for (const Triangle& t : m.triangles)
    for (int c = 0; c < 3 && lifted < 0; ++c)
      if (on_loop[t[c]] && !on_loop[t[(c + 1) % 3]]) lifted = t[(c + 1) % 3];
  m.positions[lifted] = {0, 0, 9};
  if (rim_vertices) *rim_vertices = loops[0];
  if (lifted_vertex) *lifted_vertex = lifted;
  return m;
}

}  // namespace

TEST(HoleFilling, HoleWhoseRimFoldsOverItIsClosedByReplacingTheBandAroundIt) {
  TriangleSoup m = sphere_with_folded_rim();
  const HoleFillStats s = fill_holes(m, {});
  EXPECT_EQ(s.filled, 1);
  EXPECT_EQ(s.left_open, 0);
  EXPECT_EQ(s.widened, 1);
  EXPECT_GT(s.replaced_triangles, 0);
  expect_closed_sphere(m);
}

// Cuts a second hole, one triangle, off the loop `rim` but in a widened band's reach: a
// triangle with a corner next to the rim, none on it, and not `avoid`.
void cut_a_triangle_next_to(TriangleSoup& m, const std::vector<int>& rim, int avoid) {
  std::vector<char> on_rim(m.positions.size(), 0), next_to_rim(m.positions.size(), 0);
  for (const int v : rim) on_rim[v] = 1;
  for (const Triangle& t : m.triangles)
    for (int c = 0; c < 3; ++c)
      if (on_rim[t[c]]) next_to_rim[t[(c + 1) % 3]] = next_to_rim[t[(c + 2) % 3]] = 1;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const Triangle& t = m.triangles[f];
    const bool off_rim = !on_rim[t[0]] && !on_rim[t[1]] && !on_rim[t[2]];
    const bool avoided = t[0] == avoid || t[1] == avoid || t[2] == avoid;
    if (off_rim && !avoided && (next_to_rim[t[0]] || next_to_rim[t[1]] || next_to_rim[t[2]])) {
      m.triangles.erase(m.triangles.begin() + static_cast<long>(f));
      return;
    }
  }
  FAIL() << "no triangle next to the rim";
}

TEST(HoleFilling, WideningTakesInASmallHoleNextToTheFoldedOneAndClosesBoth) {
  std::vector<int> rim;
  int lifted = -1;
  TriangleSoup m = sphere_with_folded_rim(&rim, &lifted);
  cut_a_triangle_next_to(m, rim, lifted);
  ASSERT_EQ(boundary_loops(m).size(), 2u);
  const HoleFillStats s = fill_holes(m, {});
  EXPECT_EQ(s.filled, 2);
  EXPECT_EQ(s.left_open, 0);
  EXPECT_EQ(s.widened, 1);
  expect_closed_sphere(m);
}

TEST(HoleFilling, AWideningThatFailsGivesBackThePatchOfTheHoleItTookIn) {
  // The blocked hole of PatchThatWouldCrossTheMeshIsNotMade, with a small hole next to it:
  // each band of the large hole takes the small one in, and no patch of its rim fits.
  TriangleSoup m = only(sphere({0, 0, 0}, 10), [](const Vec3& p) { return p.z < 8; });
  const std::vector<int> rim = boundary_loops(m).at(0);
  cut_a_triangle_next_to(m, rim, -1);
  append(m, sphere({0, 0, 7}, 4, 2));
  ASSERT_EQ(boundary_loops(m).size(), 2u);
  const HoleFillStats s = fill_holes(m, {});
  EXPECT_EQ(s.filled, 1);
  EXPECT_EQ(s.left_open, 1);
  EXPECT_EQ(s.widened, 0);
  EXPECT_EQ(boundary_loops(m).size(), 1u);
  EXPECT_NO_THROW(validate_mesh(m, "one hole open"));
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(HoleFilling, ABandTakesInAnOpenNeighbourHoleButNeverAClosedOneOrAGoneTriangle) {
  TriangleSoup m = only(sphere({0, 0, 0}, 10), [](const Vec3& p) { return p.z < 8; });
  cut_a_triangle_next_to(m, boundary_loops(m).at(0), -1);
  const std::vector<std::vector<int>> loops = boundary_loops(m);
  ASSERT_EQ(loops.size(), 2u);
  const int large = loops[0].size() > loops[1].size() ? 0 : 1, small = 1 - large;
  hole_detail::HoleMap holes{std::vector<int>(m.positions.size(), -1), loops,
                             std::vector<char>(2, 0), std::vector<char>(m.triangles.size(), 0)};
  for (int l = 0; l < 2; ++l)
    for (const int v : loops[l]) holes.at_vertex[v] = l;
  const hole_detail::TriangleAdjacency adjacency(m);
  const auto w = hole_detail::widen_hole(m, adjacency, holes, large, 1);
  ASSERT_TRUE(w.has_value());
  EXPECT_EQ(w->holes, (std::vector<int>{0, 1}));
  // Its rim: a simple loop of vertices off both holes, each edge on a triangle that stays.
  std::vector<int> sorted = w->loop;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  for (const int v : w->loop) EXPECT_EQ(holes.at_vertex[v], -1);
  for (std::size_t k = 0; k < w->loop.size(); ++k) {
    const int f = adjacency.triangle_along(w->loop[k], w->loop[(k + 1) % w->loop.size()]);
    ASSERT_GE(f, 0);
    EXPECT_FALSE(std::binary_search(w->replaced.begin(), w->replaced.end(), f));
  }
  holes.closed[small] = 1;  // a cap's loop, say
  EXPECT_FALSE(hole_detail::widen_hole(m, adjacency, holes, large, 1).has_value());
  holes.closed[small] = 0;
  holes.gone[w->replaced.front()] = 1;  // in another band
  EXPECT_FALSE(hole_detail::widen_hole(m, adjacency, holes, large, 1).has_value());
}

TEST(HoleFilling, ANeedleOfTheCapOnARimThatClimbsTheSurfaceIsClosedByItsOwnTriangle) {
  // The cut ball of ObjectCutByTheScanGetsACapInTheBorderPlane with one rim corner pulled 12 mm
  // out along the border and 2 mm into the scan, as decimation leaves a rim: the cap's outline
  // has a needle of under 20 degrees there. Where no cap of the loop as it is fits, the
  // triangle over the needle's three corners closes it before the rest is capped.
  const Volume v = scan();
  TriangleSoup m = only(sphere(v.index_to_world({20, 20, 3}), 9),
                        [&](const Vec3& p) { return v.world_to_index(p).z >= 0; });
  const std::vector<std::vector<int>> loops = boundary_loops(m);
  ASSERT_EQ(loops.size(), 1u);
  const std::vector<int>& loop = loops[0];
  const int n = static_cast<int>(loop.size());
  Vec3 centroid{0, 0, 0};
  for (const int c : loop) centroid = centroid + m.positions[c] / n;
  const int a = loop[n - 1], b = loop[0], c = loop[1];
  Vec3 out = m.positions[b] - centroid;
  out.z = 0;  // the grid turns about z: its slices are planes of constant z
  m.positions[b] = m.positions[b] + out / norm(out) * 12.0 + Vec3{0, 0, 2};
  // A speck under the needle's side from a, at the first slice: the strip dropped from that
  // side to the border passes through it (as through the surface under a real needle), the
  // needle's own triangle passes over it.
  Vec3 under = (m.positions[a] + m.positions[b]) * 0.5;
  under.z = v.index_to_world({0, 0, 0}).z;
  append(m, sphere(under, 0.4, 1));
  ASSERT_EQ(count_self_intersections(m), 0);
  const HoleFillStats s = fill_holes(m, {&v, 3.0, {}});
  EXPECT_EQ(s.capped, 1);
  EXPECT_EQ(s.left_open, 0);
  EXPECT_TRUE(summarize_topology(m).closed());
  EXPECT_NO_THROW(validate_mesh(m, "capped ball"));
  EXPECT_EQ(count_self_intersections(m), 0);
  const auto has = [&](int x, int y, int z) {
    return std::any_of(m.triangles.begin(), m.triangles.end(), [&](const Triangle& t) {
      for (int k = 0; k < 3; ++k)
        if (t[k] == x && t[(k + 1) % 3] == y && t[(k + 2) % 3] == z) return true;
      return false;
    });
  };
  EXPECT_TRUE(has(c, b, a)) << "the needle's own triangle, run against the rim";
}
