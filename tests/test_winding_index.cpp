// The ray-crossing winding number behind the repair's nesting test (mesh_orientation.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "refine/mesh/winding_index.h"
#include "test_support.h"

using namespace refine;

namespace {

// The reference: the sum of the triangles' solid angles over 4 pi (Van Oosterom and Strackee).
double solid_angle_winding(const TriangleSoup& m, const Vec3& p) {
  double sum = 0;
  for (const Triangle& t : m.triangles) {
    const Vec3 a = m.positions[t[0]] - p, b = m.positions[t[1]] - p, c = m.positions[t[2]] - p;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    sum += 2 * std::atan2(dot(a, cross(b, c)),
                          la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la);
  }
  return sum / (4 * M_PI);
}

std::vector<int> all_faces(const TriangleSoup& m) {
  std::vector<int> f(m.triangles.size());
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = static_cast<int>(i);
  return f;
}

// A box of unit cubes' faces, as marching cubes on a block leaves it: vertices on the grid.
TriangleSoup block_surface(int n) {
  TriangleSoup s;
  auto quad = [&](Vec3 o, Vec3 du, Vec3 dv) {
    const int b = static_cast<int>(s.positions.size());
    s.positions.insert(s.positions.end(), {o, o + du, o + du + dv, o + dv});
    s.triangles.push_back({b, b + 1, b + 2});
    s.triangles.push_back({b, b + 2, b + 3});
  };
  const double m = n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double a = i, b = j;
      quad({a, b, 0}, {0, 1, 0}, {1, 0, 0});  // z = 0, facing -z
      quad({a, b, m}, {1, 0, 0}, {0, 1, 0});
      quad({a, 0, b}, {1, 0, 0}, {0, 0, 1});  // y = 0, facing -y
      quad({a, m, b}, {0, 0, 1}, {1, 0, 0});
      quad({0, a, b}, {0, 0, 1}, {0, 1, 0});  // x = 0, facing -x
      quad({m, a, b}, {0, 1, 0}, {0, 0, 1});
    }
  return s;
}

}  // namespace

// The nesting test's ray count agrees with the solid angles, at random points and at grid
// points of a block's faces (marching cubes puts vertices on the grid; the oblique ray keeps
// them off the projected edges).
TEST(WindingIndex, AgreesWithTheSolidAngleSum) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> box(-14, 14);
  const TriangleSoup ball = refine::testing::sphere_soup({0.5, -0.25, 1}, 10, 3);
  TriangleSoup inward_mesh = refine::testing::sphere_soup({-2, 1, 0}, 6, 2);
  for (Triangle& tri : inward_mesh.triangles) std::swap(tri[1], tri[2]);  // -1 inside
  const TriangleSoup& inward = inward_mesh;
  const TriangleSoup block = block_surface(6);
  int inside = 0;
  for (const TriangleSoup* m : {&ball, &inward, &block}) {
    const WindingIndex index(*m, all_faces(*m));
    for (int k = 0; k < 3000; ++k) {
      Vec3 p{box(rng), box(rng), box(rng)};
      if (m == &block && k % 2) {  // on the grid, off the faces (0 and 6)
        auto grid = [&] {
          const double g = std::round(box(rng) / 2.8) + 3;
          return g == 0 || g == 6 ? g + 0.5 : g;
        };
        p = {grid(), grid(), grid()};
      }
      const int w = index.winding_number(p);
      ASSERT_EQ(w, std::lround(solid_angle_winding(*m, p)))
          << k << " at " << p.x << " " << p.y << " " << p.z;
      inside += w != 0;
    }
  }
  EXPECT_GT(inside, 800);  // inside and outside were both asked
  EXPECT_LT(inside, 8000);
}

// Points on (or within rounding of) the projections of a sphere's edges, along an axis: the
// edge's two triangles evaluate it in one order, so exactly one of them counts the point. Below
// the sphere the ray enters and leaves it (0); at its centre's height, inside (1).
TEST(WindingIndex, PointsOnProjectedSharedEdgesCountOnce) {
  const TriangleSoup ball = refine::testing::sphere_soup({0.37, -0.21, 0.13}, 9.7, 3);
  const WindingIndex index(ball, all_faces(ball), {0, 0, 1});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> along(0, 1);
  int asked = 0;
  for (const Triangle& t : ball.triangles)
    for (int c = 0; c < 3; ++c) {
      const Vec3& a = ball.positions[t[c]];
      const Vec3& b = ball.positions[t[(c + 1) % 3]];
      const Vec3 q = a + (b - a) * along(rng);
      for (const double z : {-100.0, 0.13}) {
        const Vec3 p{q.x, q.y, z};
        // At the centre's height, only well inside the outline (near it the point is near
        // the surface, where the solid angles round either way).
        if (z > 0 && std::hypot(q.x - 0.37, q.y + 0.21) > 0.8 * 9.7) continue;
        ASSERT_EQ(index.winding_number(p), std::lround(solid_angle_winding(ball, p)))
            << p.x << " " << p.y << " " << p.z;
        ++asked;
      }
    }
  EXPECT_GT(asked, 5000);
}

// Along a grid axis, points on the projected edges and corners of the block's faces: each
// edge counts for one of its two triangles.
TEST(WindingIndex, PointsOnProjectedEdgesCountOnce) {
  const TriangleSoup block = block_surface(6);
  const WindingIndex index(block, all_faces(block), {0, 0, 1});
  for (int i = 1; i < 12; ++i)
    for (int j = 1; j < 12; ++j)
      for (const double z : {-1.0, 2.5, 7.0}) {
        const Vec3 p{0.5 * i, 0.5 * j, z};
        const int expected = z > 0 && z < 6 ? 1 : 0;
        ASSERT_EQ(index.winding_number(p), expected) << p.x << " " << p.y << " " << p.z;
      }
}
