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
#include "refine/mesh/triangle_intersection.h"
#include "test_support.h"

using namespace refine;
using PairSet = std::set<std::pair<int, int>>;

namespace {

// A double cone: a ring of `valence` vertices, jittered by `jitter` ring spacings, joined to two
// poles; with a sphere through its equator, so that other sheets cross the fans too.
TriangleSoup fan_poles_and_a_sphere(int valence, double jitter, unsigned seed) {
  TriangleSoup m;
  const double r = 10, h = 12, spacing = 2 * M_PI * r / valence;
  m.positions = {{0, 0, h}, {0, 0, -h}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < valence; ++i) {
    const double a = 2 * M_PI * i / valence;
    m.positions.push_back(Vec3{r * std::cos(a), r * std::sin(a), 0} +
                          Vec3{u(rng), u(rng), u(rng)} * (jitter * spacing));
  }
  for (int i = 0; i < valence; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % valence;
    m.triangles.push_back({0, a, b});
    m.triangles.push_back({1, b, a});
  }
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
