// The per-vertex state the operators share lives on the mesh (mesh.h): these tests check
// that it follows copies, splits, collapses and garbage collection, and that ED records it.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/remesh.h"
#include "refine/phantom/phantom.h"

using namespace refine;

namespace {

using Key = std::array<double, 3>;
Key key(const Vec3& p) {
  return {p.x, p.y, p.z};
}

// Marks every vertex with state derived from its index, and returns the marks by position.
std::map<Key, double> mark(Mesh& m) {
  std::map<Key, double> marks;
  for (const VertexHandle v : m.vertices()) {
    const double w = 0.5 + 0.001 * v.idx();
    m.wall_thickness_mm(v) = w;
    m.travel_mm(v) = 2 * w;
    m.edge_status(v) = EdgeStatus::Crowded;
    m.set_held_back(v, v.idx() % 2 == 0);
    m.ed_position(v) = m.point(v) + Vec3{w, 0, 0};
    m.wall_clear_at(v) = m.point(v) + Vec3{0, w, 0};
    marks[key(m.point(v))] = w;
  }
  return marks;
}

Mesh sphere(double radius) {
  Ellipsoid e;
  e.centre = {10, -5, 3};
  e.semi_axes = {radius, radius, radius};
  InitialMeshSpec spec;
  spec.max_deviation_mm = 0;
  return initial_mesh(e, spec);
}

}  // namespace

TEST(MeshState, CopiesCarryEveryVertexProperty) {
  Mesh m = sphere(10);
  mark(m);
  const Mesh copy = m;
  Mesh assigned;
  assigned = m;
  for (const Mesh* c : {&copy, static_cast<const Mesh*>(&assigned)})
    for (const VertexHandle v : m.vertices()) {
      EXPECT_EQ(c->wall_thickness_mm(v), m.wall_thickness_mm(v));
      EXPECT_EQ(c->travel_mm(v), m.travel_mm(v));
      EXPECT_EQ(c->edge_status(v), EdgeStatus::Crowded);
      EXPECT_EQ(c->held_back(v), v.idx() % 2 == 0);
      EXPECT_EQ(c->ed_position(v), m.ed_position(v));
      EXPECT_EQ(c->wall_clear_at(v), m.wall_clear_at(v));
    }
}

TEST(MeshState, FollowsSplitsCollapsesAndGarbageCollection) {
  for (const double scale : {0.5, 2.5}) {  // splits, then mostly collapses
    SCOPED_TRACE(scale);
    Mesh m = sphere(10);
    const std::map<Key, double> marks = mark(m);
    RemeshParams p;
    p.target_edge_mm = scale * mean_edge_length(m);
    const RemeshStats s = remesh_resolution(m, p);
    ASSERT_GT(scale < 1 ? s.splits : s.collapses, 0);
    int kept = 0, fresh = 0;
    for (const VertexHandle v : m.vertices()) {
      const auto it = marks.find(key(m.point(v)));
      if (m.edge_status(v) == EdgeStatus::NotDetected) {
        // Made by a split or moved by a collapse: the state of a vertex no ED has seen.
        ++fresh;
        EXPECT_TRUE(std::isnan(m.wall_thickness_mm(v)));
        EXPECT_EQ(m.travel_mm(v), 0.0);
        EXPECT_FALSE(m.held_back(v));
        EXPECT_TRUE(std::isnan(m.ed_position(v).x));
        EXPECT_TRUE(std::isnan(m.wall_clear_at(v).x));  // no probe was made here
        continue;
      }
      // Untouched: still where it was, with its own marks (vertex numbers changed).
      ASSERT_NE(it, marks.end()) << "a vertex that kept its state moved";
      EXPECT_EQ(m.wall_thickness_mm(v), it->second);
      EXPECT_EQ(m.travel_mm(v), 2 * it->second);
      EXPECT_EQ(m.ed_position(v), (m.point(v) + Vec3{it->second, 0, 0}));
      EXPECT_EQ(m.wall_clear_at(v), (m.point(v) + Vec3{0, it->second, 0}));
      ++kept;
    }
    EXPECT_GT(kept, 0);
    // Every split makes a vertex and every collapse moves the one it keeps; a collapse
    // removes one vertex, which may be a split's.
    EXPECT_GE(fresh, s.splits - s.collapses);
    EXPECT_GT(fresh, 0);
  }
}

TEST(MeshState, EdgeDetectionRecordsStatusAndHeldBack) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  Mesh m = initial_mesh(spec.objects[0], InitialMeshSpec{});
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  const EdgeDetectorStats s = ScaleSpaceEdgeDetector(v, p).apply(m);
  int found = 0, held = 0, undetected = 0;
  for (const VertexHandle h : m.vertices()) {
    found += m.edge_status(h) == EdgeStatus::Found;
    held += m.held_back(h);
    undetected += m.edge_status(h) == EdgeStatus::NotDetected;
    EXPECT_EQ(m.travel_mm(h), 0.0);
  }
  EXPECT_EQ(undetected, 0);
  EXPECT_EQ(found, s.status.found);
  EXPECT_GT(found, 0);
  EXPECT_EQ(held, s.held_back);
}
