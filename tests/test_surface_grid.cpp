// The crossing checks' broad phase (surface_grid.h) around fan poles: the pairs it finds are
// the pairs a test of every pair finds, within a pole's fan, between fans and with other sheets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <utility>

#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/triangle_index.h"
#include "refine/mesh/triangle_intersection.h"
#include "test_support.h"

using namespace refine;
using PairSet = std::set<std::pair<int, int>>;

namespace {

// A double cone: a ring of `valence` vertices, jittered by `jitter` ring spacings, joined to two
// poles; with a sphere through its equator, so that other sheets cross the fans too.
TriangleSoup fan_poles_and_a_sphere(int valence, double jitter, unsigned seed) {
  const double r = 10, spacing = 2 * M_PI * r / valence;
  TriangleSoup m = refine::testing::double_cone_soup(valence, r, 12);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t v = 2; v < m.positions.size(); ++v)
    m.positions[v] = m.positions[v] + Vec3{u(rng), u(rng), u(rng)} * (jitter * spacing);
  append(m, refine::testing::sphere_soup({r, 0, 0}, 3, 2));
  return m;
}

PairSet pairs_by_testing_all(const TriangleSoup& m) {
  PairSet out;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (std::size_t g = f + 1; g < m.triangles.size(); ++g)
      if (triangles_cross(m.positions, m.triangles[f], m.triangles[g]))
        out.insert({static_cast<int>(f), static_cast<int>(g)});
  return out;
}

}  // namespace

TEST(SurfaceGrid, CrossingPairsAroundFanPolesAreThoseOfTestingEveryPair) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    const TriangleSoup m = fan_poles_and_a_sphere(300, 4, seed);
    const std::vector<int> hub = hub_of_triangles(m.triangles, m.positions.size());
    ASSERT_EQ(hub[0], 0);  // the poles are hubs
    ASSERT_EQ(hub[1], 1);
    const PairSet truth = pairs_by_testing_all(m);
    int in_one_fan = 0, with_the_sphere = 0;
    for (const auto& [f, g] : truth) {
      in_one_fan += hub[f] >= 0 && hub[f] == hub[g];
      with_the_sphere += hub[f] < 0 || hub[g] < 0;
    }
    std::printf("seed %u: %zu crossing pairs, %d within a fan, %d with the sphere\n", seed,
                truth.size(), in_one_fan, with_the_sphere);
    ASSERT_GT(in_one_fan, 0);  // the test sees every kind of pair
    ASSERT_GT(with_the_sphere, 0);
    const auto found = crossing_pairs(m);
    EXPECT_EQ(PairSet(found.begin(), found.end()), truth);
    EXPECT_EQ(found.size(), truth.size());  // each pair once
    // A subset: the pairs with at least one triangle of it, whichever end is in it.
    std::vector<int> subset;
    for (int f = 0; f < static_cast<int>(m.triangles.size()); f += 3) subset.push_back(f);
    PairSet expected;
    for (const auto& p : truth)
      if (p.first % 3 == 0 || p.second % 3 == 0) expected.insert(p);
    const auto some = crossing_pairs_involving(m, subset);
    EXPECT_EQ(PairSet(some.begin(), some.end()), expected);
  }
}

// The guard's rounds, the first over every moving triangle and the later ones over the few
// around held-back vertices, may not miss a pair that the moves make cross.
TEST(SurfaceGrid, TheGuardLeavesNoNewCrossingAroundFanPoles) {
  const TriangleSoup m = fan_poles_and_a_sphere(300, 0.3, 5);
  const PairSet before = pairs_by_testing_all(m);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> target = m.positions;
  for (Vec3& p : target) p = p + Vec3{u(rng), u(rng), u(rng)} * 0.6;
  TriangleSoup unguarded = m;
  unguarded.positions = target;
  int new_unguarded = 0;
  for (const auto& p : pairs_by_testing_all(unguarded)) new_unguarded += !before.count(p);
  ASSERT_GT(new_unguarded, 20);
  const CrossingGuardStats s = hold_back_crossing_moves(Mesh::from_soup(m, "fans"), target, 2);
  EXPECT_GT(s.rounds, 2);
  TriangleSoup after = m;
  after.positions = target;
  for (const auto& p : pairs_by_testing_all(after))
    EXPECT_TRUE(before.count(p)) << "new crossing " << p.first << ", " << p.second;
}

// The index behind ES and remeshing (triangle_index.h) around fan poles, after its faces moved
// (often enough for its lists to be made again), left and came back, swapped their corners
// (out of the pole's group) and were added past its first faces: it answers as a test of
// every triangle does, for new triangles that share the pole with its fan, share an edge of
// it, or share nothing.
TEST(SurfaceGrid, TheTriangleIndexAgreesWithTestingEveryTriangleAroundFanPoles) {
  TriangleSoup m = fan_poles_and_a_sphere(300, 0.5, 21);
  std::vector<Vec3> p = m.positions;
  std::vector<Triangle> faces = m.triangles;
  TriangleIndex index(p, faces);
  std::vector<char> removed(faces.size(), 0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const int ring = 300;
  for (int round = 0; round < 12; ++round)
    for (int v = 2; v < 2 + ring; v += 3) {
      p[v] = p[v] + Vec3{u(rng), u(rng), u(rng)} * 0.03;
      index.move_vertex(v, p[v]);
      for (std::size_t f = 0; f < faces.size(); ++f) {
        const Triangle& t = faces[f];
        if (t[0] != v && t[1] != v && t[2] != v) continue;
        if (rng() % 7 == 0) {
          index.remove(static_cast<int>(f));
          removed[f] = 1;
        } else {
          index.replace(static_cast<int>(f), t);
          removed[f] = 0;
        }
      }
    }
  // Swaps in the top fan (faces 2i: pole, ring i, ring i + 1), as ES makes them: one triangle
  // stays at the pole, the other leaves its group.
  for (int i = 0; i + 1 < ring; i += 10) {
    const int a = 2 + i, b = 3 + i, c = 4 + i % (ring - 2);
    faces[2 * i] = {0, a, c};
    faces[2 * i + 2] = {a, b, c};
    for (const int f : {2 * i, 2 * i + 2}) {
      index.replace(f, faces[f]);
      removed[f] = 0;
    }
  }
  // And faces past the first: copies of bottom-fan triangles, lifted.
  for (int i = 1; i < ring; i += 25) {
    const int v = static_cast<int>(p.size());
    p.push_back(p[2 + i] + Vec3{0, 0, 0.5});
    index.move_vertex(v, p[v]);
    faces.push_back({1, 2 + i, v});
    removed.push_back(0);
    index.replace(static_cast<int>(faces.size()) - 1, faces.back());
  }
  const int extra = static_cast<int>(p.size());
  p.resize(extra + 1);
  std::uniform_int_distribution<int> any_ring(2, 1 + ring);
  int crossing[3] = {0, 0, 0}, queries[3] = {0, 0, 0};
  Triangle last_at_a_pole[2] = {{-1, -1, -1}, {-1, -1, -1}};
  bool last_crossed[2] = {false, false};
  for (int q = 0; q < 600; ++q) {
    const int kind = q % 3;
    const int pole = q % 2;
    const int a = any_ring(rng), near_a = 2 + (a - 2 + 1 + static_cast<int>(rng() % 4)) % ring;
    p[extra] = p[a] + Vec3{u(rng), u(rng), u(rng)} * 3.0;
    index.move_vertex(extra, p[extra]);
    const Triangle t = kind == 0   ? Triangle{pole, a, any_ring(rng)}  // the pole's group
                       : kind == 1 ? Triangle{pole, a, extra}          // with an edge to the ring
                                   : Triangle{a, extra, near_a};       // no hub corner
    if (t[1] == t[2]) continue;
    bool brute = false;
    for (std::size_t f = 0; f < faces.size() && !brute; ++f)
      brute = !removed[f] && triangles_cross(p, t, faces[f]);
    crossing[kind] += brute;
    ++queries[kind];
    EXPECT_EQ(index.crosses_any(t, {}), brute) << "query " << q << " of kind " << kind;
    EXPECT_EQ(index.crosses_any(std::vector<Triangle>{t}, {}), brute) << "query " << q;
    // With the last one at the other pole (a ring of new triangles, as a collapse tests):
    // each is passed over its own pole's group only.
    if (kind == 0 && last_at_a_pole[1 - pole][0] >= 0) {
      const Triangle& other = last_at_a_pole[1 - pole];
      EXPECT_EQ(index.crosses_any(std::vector<Triangle>{t, other}, {}),
                brute || last_crossed[1 - pole] || triangles_cross(p, t, other))
          << "query " << q;
    }
    if (kind == 0) last_at_a_pole[pole] = t, last_crossed[pole] = brute;
  }
  for (int kind = 0; kind < 3; ++kind) {
    std::printf("kind %d: %d of %d new triangles cross\n", kind, crossing[kind], queries[kind]);
    EXPECT_GT(crossing[kind], queries[kind] / 10);  // the queries test both answers
    EXPECT_LT(crossing[kind], queries[kind] * 9 / 10);
  }
}

// A new triangle at a fan's hub that reaches past the fan is cut by the far edge of one of the
// fan's triangles, and by nothing else: its own far edge is clear of the fan, and the fan's
// surfaces meet it only in the pole's group, which a query at the pole passes over in its cells.
TEST(SurfaceGrid, TheTriangleIndexSeesAFansFarEdgeCutANewTriangleAtTheHub) {
  const int valence = 40;
  std::vector<Vec3> p = {{0, 0, 0}};
  std::vector<Triangle> fan;
  for (int i = 0; i < valence; ++i) {
    const double a = 2 * M_PI * (i + 0.5) / valence;
    p.push_back({10 * std::cos(a), 10 * std::sin(a), 0});
  }
  for (int i = 0; i < valence; ++i) fan.push_back({0, 1 + i, 1 + (i + 1) % valence});
  p.push_back({40, 0, 1});
  p.push_back({40, 0, -1});
  const Triangle reaching{0, valence + 1, valence + 2};
  std::vector<int> cut;
  for (std::size_t f = 0; f < fan.size(); ++f)
    if (triangles_cross(p, reaching, fan[f])) cut.push_back(static_cast<int>(f));
  ASSERT_EQ(cut.size(), 1u);
  const TriangleIndex index(p, fan);
  EXPECT_TRUE(index.crosses_any(reaching, {}));
  EXPECT_FALSE(index.crosses_any(reaching, cut));  // the cut one, skipped
  // The static checks find the pair too, with the new triangle in the fan's group.
  TriangleSoup with_it{p, fan};
  with_it.triangles.push_back(reaching);
  const auto pairs = crossing_pairs(with_it);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(cut[0], valence));
}
