// The repair stage (meshes as real tools write them) and the crossing guard.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "refine/core/errors.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_index.h"
#include "refine/mesh/triangle_intersection.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;

namespace {

TriangleSoup sphere(const Vec3& centre, double radius, int subdivisions = 2) {
  return refine::testing::sphere_soup(centre, radius, subdivisions);
}

double volume6(const TriangleSoup& m) {
  double v = 0;
  for (const Triangle& t : m.triangles)
    v += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
  return v;
}

// Every triangle with its own three vertices, as STL stores them.
TriangleSoup as_soup(const TriangleSoup& m) {
  TriangleSoup soup;
  for (const Triangle& t : m.triangles) {
    const int base = static_cast<int>(soup.positions.size());
    for (int c : t) soup.positions.push_back(m.positions[c]);
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  return soup;
}

TriangleSoup join(TriangleSoup a, const TriangleSoup& b) {
  append(a, b);
  return a;
}

RepairParams keep_all() {
  RepairParams p;
  p.min_component_triangles = 1;
  return p;
}

}  // namespace

TEST(Repair, CleanMeshIsLeftAlone) {
  TriangleSoup m = sphere({0, 0, 0}, 10);
  const TriangleSoup before = m;
  const RepairStats s = repair_mesh(m, RepairParams{}, "clean");
  EXPECT_FALSE(s.changed()) << s.summary();
  EXPECT_EQ(m.triangles, before.triangles);
  EXPECT_EQ(m.positions.size(), before.positions.size());
}

TEST(Repair, TriangleSoupIsWeldedIntoOneClosedSurface) {
  const TriangleSoup clean = sphere({5, -3, 2}, 10);
  TriangleSoup m = as_soup(clean);
  const RepairStats s = repair_mesh(m, RepairParams{}, "soup");
  EXPECT_EQ(m.positions.size(), clean.positions.size());
  EXPECT_EQ(s.merged_vertices,
            static_cast<int>(3 * clean.triangles.size() - clean.positions.size()));
  const TopologySummary t = summarize_topology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, 0);
}

TEST(Repair, WrongWayTrianglesAndInwardSurfacesAreTurned) {
  TriangleSoup m = sphere({0, 0, 0}, 10);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);  // all inward
  for (std::size_t f = 0; f < m.triangles.size(); f += 7)
    std::swap(m.triangles[f][1], m.triangles[f][2]);
  EXPECT_THROW(validate_mesh(m, "x"), InvalidInput);
  const RepairStats s = repair_mesh(m, RepairParams{}, "flipped");
  EXPECT_GT(s.flipped_triangles, 0);
  EXPECT_GT(volume6(m), 0);  // outward
  validate_mesh(m, "repaired");
}

TEST(Repair, VertexJoiningTwoSurfacesBecomesTwoVertices) {
  // Two spheres touching in one shared vertex (a "bow tie"), as marching cubes makes them
  // where two objects meet at a voxel corner.
  TriangleSoup a = sphere({0, 0, 0}, 10), b = sphere({0, 0, 0}, 10);
  const auto top = std::max_element(a.positions.begin(), a.positions.end(),
                                    [](const Vec3& p, const Vec3& q) { return p.z < q.z; }) -
                   a.positions.begin();
  const auto bottom = std::min_element(b.positions.begin(), b.positions.end(),
                                       [](const Vec3& p, const Vec3& q) { return p.z < q.z; }) -
                      b.positions.begin();
  const Vec3 shift = a.positions[top] - b.positions[bottom];
  for (Vec3& p : b.positions) p += shift;  // b's bottom vertex now coincides with a's top
  TriangleSoup m = join(a, b);
  const RepairStats s = repair_mesh(m, keep_all(), "bow tie");
  EXPECT_EQ(s.merged_vertices, 1);
  EXPECT_EQ(s.split_vertices, 1);
  const TopologySummary t = summarize_topology(m);
  EXPECT_EQ(t.components, 2);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.genus, 0);
}

TEST(Repair, EdgeOnFourTrianglesComesApartIntoSheets) {
  // Two closed surfaces sharing one edge: four triangles on it.
  TriangleSoup a = sphere({0, 0, 0}, 10);
  TriangleSoup b = a;
  const Triangle& t = a.triangles[0];
  const Vec3 p = a.positions[t[0]], q = a.positions[t[1]];
  // Reflect b through the plane that holds the edge pq and the sphere's centre's tangent
  // direction, so b sits outside a and shares exactly the edge pq.
  const Vec3 mid = (p + q) * 0.5, n = normalized(mid);
  for (Vec3& x : b.positions) x = x + n * (-2 * dot(x - mid, n));
  for (auto& tri : b.triangles) std::swap(tri[1], tri[2]);
  TriangleSoup m = join(a, b);
  const RepairStats s = repair_mesh(m, keep_all(), "shared edge");
  EXPECT_GE(s.merged_vertices, 2);
  EXPECT_GE(s.split_vertices, 2);
  validate_mesh(m, "repaired");
  EXPECT_EQ(summarize_topology(m).components, 2);
}

TEST(Repair, ZeroAreaAndDuplicateTrianglesAreRemoved) {
  TriangleSoup m = sphere({0, 0, 0}, 10);
  const std::size_t n = m.triangles.size();
  m.triangles.push_back(m.triangles[3]);  // duplicate
  // A zero-area sliver: a new vertex on the middle of edge (a, b) of triangle 0, and the
  // triangle (a, b, mid) of zero area that marching cubes leaves at a vertex on the iso-value.
  const Triangle t = m.triangles[0];
  m.positions.push_back((m.positions[t[0]] + m.positions[t[1]]) * 0.5);
  const int mid = static_cast<int>(m.positions.size()) - 1;
  m.triangles.push_back({t[0], t[1], mid});
  const RepairStats s = repair_mesh(m, RepairParams{}, "slivers");
  EXPECT_EQ(s.dropped_duplicates, 1);
  EXPECT_EQ(s.collapsed_degenerate, 1);
  validate_mesh(m, "repaired");
  EXPECT_LE(m.triangles.size(), n);
}

TEST(Repair, SpecksAreDroppedButNeverTheLargestComponent) {
  TriangleSoup m = join(sphere({0, 0, 0}, 10), sphere({30, 0, 0}, 1, 0));  // 320 and 20 triangles
  const RepairStats s = repair_mesh(m, RepairParams{}, "specks");
  EXPECT_EQ(s.dropped_components, 1);
  EXPECT_EQ(s.dropped_component_triangles, 20);
  EXPECT_EQ(summarize_topology(m).components, 1);
  TriangleSoup only_small = sphere({0, 0, 0}, 1, 0);
  repair_mesh(only_small, RepairParams{}, "small");
  EXPECT_EQ(only_small.triangles.size(), 20u);
}

TEST(Repair, OpenSurfaceKeepsItsBoundary) {
  TriangleSoup m = sphere({0, 0, 0}, 10);
  std::vector<Triangle> upper;
  for (const Triangle& t : m.triangles)
    if (m.positions[t[0]].z + m.positions[t[1]].z + m.positions[t[2]].z > 0) upper.push_back(t);
  m.triangles = upper;
  for (std::size_t f = 0; f < m.triangles.size(); f += 5)
    std::swap(m.triangles[f][1], m.triangles[f][2]);
  const RepairStats s = repair_mesh(m, RepairParams{}, "open");
  EXPECT_GT(s.flipped_triangles, 0);
  validate_mesh(m, "repaired");
  EXPECT_FALSE(summarize_topology(m).closed());
}

TEST(Repair, MoebiusStripIsRefusedNamingTheProblem) {
  TriangleSoup m;
  const int n = 12;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n, half = a / 2;
    for (double s : {-1.0, 1.0})
      m.positions.push_back({(10 + s * 2 * std::cos(half)) * std::cos(a),
                             (10 + s * 2 * std::cos(half)) * std::sin(a), s * 2 * std::sin(half)});
  }
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1;
    int b0 = 2 * ((i + 1) % n), b1 = b0 + 1;
    if (i == n - 1) std::swap(b0, b1);  // the half twist
    m.triangles.push_back({a0, b0, a1});
    m.triangles.push_back({a1, b0, b1});
  }
  try {
    repair_mesh(m, keep_all(), "strip.off");
    FAIL() << "a Moebius strip was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("strip.off"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not orientable"), std::string::npos) << e.what();
  }
}

// The guard: a bump pushed up through another sheet's edge is held back where it would cut
// the sheet; the part of it that does not reach the other sheet moves freely; crossings that
// existed are no reason to stop.
TEST(CrossingGuard, SheetIsStoppedShortOfAnotherSheet) {
  auto grid = [](double z, double x0, int n) {
    TriangleSoup s;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) s.positions.push_back({x0 + i, static_cast<double>(j), z});
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int a = j * (n + 1) + i;
        s.triangles.push_back({a, a + 1, a + n + 2});
        s.triangles.push_back({a, a + n + 2, a + n + 1});
      }
    return s;
  };
  const TriangleSoup lower = grid(0, 0, 10),
                     upper = grid(1, 4.5, 10);  // upper covers x in [4.5, 14.5]
  const TriangleSoup m = join(lower, upper);
  ASSERT_EQ(count_self_intersections(m), 0);
  auto bump = [&] {
    std::vector<Vec3> t = m.positions;
    for (std::size_t v = 0; v < lower.positions.size(); ++v)
      if (t[v].x <= 7) t[v].z += 2;
    return t;
  };
  TriangleSoup unguarded = m;
  unguarded.positions = bump();
  ASSERT_GT(count_self_intersections(unguarded), 0);
  std::vector<Vec3> target = bump();
  const CrossingGuardStats s = hold_back_crossing_moves(Mesh::from_soup(m, "sheets"), target, 2);
  TriangleSoup after = m;
  after.positions = target;
  EXPECT_EQ(count_self_intersections(after), 0);
  EXPECT_GT(s.held_back, 0);
  EXPECT_GT(s.rounds, 2);  // the rounds after the first test the triangles around held-back ones
  int free_moves = 0;
  for (std::size_t v = 0; v < lower.positions.size(); ++v) {
    EXPECT_LE(target[v].z, 2.0);
    EXPECT_GE(target[v].z, 0.0);
    if (m.positions[v].x <= 3) free_moves += target[v].z == 2.0;
  }
  EXPECT_EQ(free_moves, 4 * 11);  // x = 0, 1, 2, 3: a triangle's reach from the upper sheet
  // Same answer on one thread.
  std::vector<Vec3> target1 = bump();
  hold_back_crossing_moves(Mesh::from_soup(m, "sheets"), target1, 1);
  for (std::size_t v = 0; v < target.size(); ++v) EXPECT_EQ(norm(target[v] - target1[v]), 0.0);
}

TEST(CrossingGuard, ExistingCrossingsDoNotBlockMoves) {
  TriangleSoup a = sphere({0, 0, 0}, 10),
               b = sphere({5, 0, 0}, 10);  // two spheres cutting each other
  const TriangleSoup m = join(a, b);
  const int before = count_self_intersections(m);
  ASSERT_GT(before, 0);
  std::vector<Vec3> target = m.positions;
  for (Vec3& p : target) p = p * 1.01;  // a small scaling keeps the same pairs crossing
  const CrossingGuardStats s = hold_back_crossing_moves(Mesh::from_soup(m, "sheets"), target, 2);
  TriangleSoup after = m;
  after.positions = target;
  EXPECT_LE(s.held_back, static_cast<int>(m.positions.size()) / 10);
  EXPECT_LE(count_self_intersections(after), before + 0);
}

// The index behind ES's check: a swap from the "valley" diagonal to the "ridge" one would
// cut a small triangle standing under the ridge; the valley itself does not.
TEST(CrossingGuard, TriangleIndexSeesWhatANewTriangleWouldCut) {
  const std::vector<Vec3> p = {{0, -1, 0},     {0, 1, 0},     {-1, 0, 2}, {1, 0, 2},
                               {0, -0.2, 1.7}, {0, 0.2, 1.7}, {0, 0, 2.4}};
  const Triangle valley0{0, 1, 2}, valley1{1, 0, 3}, obstacle{4, 5, 6};
  const TriangleIndex index(p, {valley0, valley1, obstacle});
  EXPECT_FALSE(index.crosses_any(valley0, {0, 1}));
  EXPECT_FALSE(index.crosses_any(valley1, {0, 1}));
  const Triangle ridge0{2, 0, 3}, ridge1{3, 1, 2};
  EXPECT_TRUE(index.crosses_any(ridge0, {0, 1}) || index.crosses_any(ridge1, {0, 1}));
  EXPECT_FALSE(index.crosses_any(ridge0, {0, 2}) || index.crosses_any(ridge1, {0, 2}));  // skipped
}

// A collapse's or a move's new ring is tested against the index with its old faces skipped;
// two of its own triangles that cut each other (here two around a shared corner, folded
// through each other) must count as well.
TEST(CrossingGuard, NewTrianglesThatCrossEachOtherAreSeen) {
  const std::vector<Vec3> p = {{0, 0, 0}, {2, -1, 0}, {2, 1, 0}, {1, 0, -1}, {1, 0.2, 1}};
  const Triangle flat{0, 1, 2}, standing{0, 3, 4};
  const TriangleIndex index(p, {flat, standing});
  EXPECT_TRUE(triangles_cross(p, flat, standing));
  EXPECT_TRUE(index.crosses_any(std::vector<Triangle>{flat, standing}, {0, 1}));
  EXPECT_FALSE(index.crosses_any(std::vector<Triangle>{flat}, {0, 1}));
}

// The index after many changes (moved corners re-registered, faces removed and put back, its
// cell lists rebuilt once the stale entries outnumber the live ones) answers as a brute-force
// test over the current triangles does.
TEST(CrossingGuard, TriangleIndexAgreesWithBruteForceAfterManyChanges) {
  const TriangleSoup s = sphere({0, 0, 0}, 10, 4);
  std::vector<Vec3> p = s.positions;
  std::vector<Triangle> faces = s.triangles;
  TriangleIndex index(p, faces);
  std::vector<char> removed(faces.size(), 0);
  std::vector<std::vector<int>> faces_of(p.size());
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int c : faces[f]) faces_of[c].push_back(static_cast<int>(f));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.15, 0.15);
  for (int round = 0; round < 40; ++round)
    for (std::size_t v = 0; v < p.size(); ++v) {
      p[v] = p[v] + Vec3{jitter(rng), jitter(rng), jitter(rng)};
      index.move_vertex(static_cast<int>(v), p[v]);
      for (int f : faces_of[v]) {
        if (rng() % 50 == 0) {
          index.remove(f);
          removed[f] = 1;
        } else {
          index.replace(f, faces[f]);
          removed[f] = 0;
        }
      }
    }
  const int base = static_cast<int>(p.size());
  std::uniform_int_distribution<std::size_t> any_face(0, faces.size() - 1);
  int crossing = 0;
  for (int q = 0; q < 300; ++q) {
    const Triangle& near = faces[any_face(rng)];
    const Triangle t{base, base + 1, base + 2};
    p.resize(base + 3);
    for (int k = 0; k < 3; ++k) {
      p[base + k] = p[near[k]] + Vec3{jitter(rng), jitter(rng), jitter(rng)} * 10.0;
      index.move_vertex(base + k, p[base + k]);
    }
    bool brute = false;
    for (std::size_t f = 0; f < faces.size() && !brute; ++f)
      brute = !removed[f] && triangles_cross(p, t, faces[f]);
    crossing += brute;
    EXPECT_EQ(index.crosses_any(t, {}), brute) << "query " << q;
    EXPECT_EQ(index.crosses_any(std::vector<Triangle>{t}, {}), brute) << "query " << q;
  }
  EXPECT_GT(crossing, 30);  // the queries test both answers
  EXPECT_LT(crossing, 270);
}

// A step's change of the crossing count, counted only where it changed the mesh, is the
// difference of the two whole-mesh counts: for moved vertices, removed triangles and new ones.
TEST(CrossingGuard, CrossingsAddedIsTheChangeOfTheWholeCount) {
  const TriangleSoup before = join(sphere({0, 0, 0}, 10, 3), sphere({6, 0, 0}, 8, 3));
  const auto all = crossing_pairs(before);
  ASSERT_GT(all.size(), 20u);
  std::vector<int> every(before.triangles.size());
  for (std::size_t f = 0; f < every.size(); ++f) every[f] = static_cast<int>(f);
  EXPECT_EQ(crossing_pairs_involving(before, every), all);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-1.5, 1.5);
  std::uniform_int_distribution<std::size_t> any_vertex(0, before.positions.size() - 1);
  int changed_count = 0;
  for (int trial = 0; trial < 12; ++trial) {
    TriangleSoup after = before;
    for (int k = 0; k < 40; ++k) {  // moves around a few places, some into the other sphere
      const std::size_t v = any_vertex(rng);
      after.positions[v] = after.positions[v] + Vec3{jitter(rng), jitter(rng), jitter(rng)};
    }
    after.triangles.erase(after.triangles.begin() + 5 * trial,
                          after.triangles.begin() + 5 * trial + 3);
    const int v = static_cast<int>(after.positions.size());
    after.positions.push_back({8.5 + 0.3 * trial, 0.5, 0.2});  // a new fan poking through
    for (int t = 0; t < 4; ++t) after.triangles.push_back({v, t, t + 1});
    const int whole = count_self_intersections(after) - count_self_intersections(before);
    changed_count += whole != 0;
    EXPECT_EQ(crossings_added(before, after), whole) << "trial " << trial;
  }
  EXPECT_GT(changed_count, 6);  // most trials change the count
}

// Split sheets are moved apart: after repair nothing touches where the bow tie was.
TEST(Repair, SplitSheetsNoLongerTouch) {
  TriangleSoup a = sphere({0, 0, 0}, 10), b = sphere({0, 0, 0}, 10);
  for (Vec3& x : b.positions) x.z = -x.z + 20;  // mirrored above a: poles meet at z = 10
  for (auto& t : b.triangles) std::swap(t[1], t[2]);
  TriangleSoup m = join(a, b);
  const RepairStats s = repair_mesh(m, keep_all(), "touching poles");
  ASSERT_EQ(s.split_vertices, 1);
  EXPECT_EQ(count_self_intersections(m), 0);
}

// A shell (a sphere inside a sphere) bounds one solid: the outer surface faces out, the
// cavity's wall faces into the cavity, however the input had them.
TEST(Repair, CavityWallFacesIntoTheCavity) {
  TriangleSoup outer = sphere({0, 0, 0}, 10), inner = sphere({0, 0, 0}, 6);
  for (auto& t : outer.triangles) std::swap(t[1], t[2]);  // both written inward
  for (auto& t : inner.triangles) std::swap(t[1], t[2]);
  TriangleSoup m = join(outer, inner);
  const RepairStats s = repair_mesh(m, keep_all(), "shell");
  EXPECT_EQ(s.reversed_components, 1);  // the outer one; the inner already faced the cavity
  const std::size_t n_outer = outer.triangles.size();
  TriangleSoup a, b;
  a.positions = b.positions = m.positions;
  a.triangles.assign(m.triangles.begin(), m.triangles.begin() + n_outer);
  b.triangles.assign(m.triangles.begin() + n_outer, m.triangles.end());
  // Components keep their order of first appearance.
  EXPECT_GT(volume6(a), 0);
  EXPECT_LT(volume6(b), 0);
}

namespace {

// An n x m grid of quads on a torus (R 10, r 3), each quad two triangles; `wrap_u`/`wrap_v`
// close it around either way (without: a cylinder or a sheet, its rim open).
TriangleSoup grid_surface(int n, int m, bool wrap_u, bool wrap_v) {
  TriangleSoup s;
  const int nu = wrap_u ? n : n + 1, nv = wrap_v ? m : m + 1;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / n * (wrap_u ? 1 : 0.8),
                   v = 2 * M_PI * j / m * (wrap_v ? 1 : 0.8);
      s.positions.push_back({(10 + 3 * std::cos(v)) * std::cos(u),
                             (10 + 3 * std::cos(v)) * std::sin(u), 3 * std::sin(v)});
    }
  auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return s;
}

}  // namespace

// chi = 2 - 2g - b per component: a handle counts on an open surface too (ch2's flying-edges
// surface after repair: genus 38 by CGAL, where closed components alone gave 0).
TEST(Topology, GenusCountsTheHandlesOfOpenComponents) {
  TriangleSoup torus = grid_surface(12, 8, true, true);
  EXPECT_EQ(summarize_topology(torus).genus, 1);
  EXPECT_EQ(summarize_topology(torus).boundary_loops, 0);
  TriangleSoup holed = torus;
  holed.triangles.erase(holed.triangles.begin(), holed.triangles.begin() + 2);  // one quad
  const TopologySummary h = summarize_topology(holed);
  EXPECT_EQ(h.boundary_loops, 1);
  EXPECT_EQ(h.genus, 1);
  const TopologySummary cylinder = summarize_topology(grid_surface(12, 8, true, false));
  EXPECT_EQ(cylinder.boundary_loops, 2);
  EXPECT_EQ(cylinder.genus, 0);
  const TopologySummary sheet = summarize_topology(grid_surface(12, 8, false, false));
  EXPECT_EQ(sheet.boundary_loops, 1);
  EXPECT_EQ(sheet.genus, 0);
  // Per component: the holed torus and a sheet beside it.
  TriangleSoup both = holed;
  append(both, grid_surface(6, 4, false, false));
  const TopologySummary b = summarize_topology(both);
  EXPECT_EQ(b.components, 2);
  EXPECT_EQ(b.boundary_loops, 2);
  EXPECT_EQ(b.genus, 1);
}

// The edge lists the soup's summaries use (sorted by a counting pass over the first vertex, then
// within each vertex): every edge once with its triangle count, in key order, as a map of
// all edges gives them.
TEST(Topology, EdgeListsAreSortedAndCountedAsAMapOfAllEdges) {
  std::mt19937 rng(3);
  TriangleSoup soup;
  const int n = 500;
  for (int v = 0; v < n; ++v) soup.positions.push_back({double(v), 0, 0});
  std::uniform_int_distribution<int> pick(0, n - 1);
  for (int f = 0; f < 3000; ++f) soup.triangles.push_back({pick(rng), pick(rng), pick(rng)});
  std::map<std::pair<int, int>, int> count;
  for (const Triangle& t : soup.triangles)
    for (int c = 0; c < 3; ++c)
      ++count[{std::min(t[c], t[(c + 1) % 3]), std::max(t[c], t[(c + 1) % 3])}];
  const std::vector<EdgeRecord> edges = edge_list(soup);
  ASSERT_EQ(edges.size(), count.size());
  std::size_t k = 0;
  for (const auto& [ab, c] : count) {
    EXPECT_EQ(edges[k].a, ab.first);
    EXPECT_EQ(edges[k].b, ab.second);
    EXPECT_EQ(edges[k].face_count, c);
    ++k;
  }
}
