// The angle repair after ED (angle_repair.h): needles and caps that ED leaves where search
// lines converge are mended on the edge, and nothing that must stay moves.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#ifndef FRACTION
#define FRACTION 0.45
#endif

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/angle_repair.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/remesh.h"
#include "refine/phantom/phantom.h"
#include "refine/quality/quality.h"
#include "test_support.h"

using namespace refine;

namespace {

struct SphereOnTheEdge {
  Ellipsoid truth;
  Volume volume;
  Mesh mesh;
};

// The paper's sphere, its clean icosphere put on the edge by one ED: every vertex found.
SphereOnTheEdge sphere_on_the_edge(const ScaleSpaceEdgeDetector*& detector_out,
                                   std::unique_ptr<ScaleSpaceEdgeDetector>& keep) {
  const PhantomSpec spec = paper_sphere_spec();
  SphereOnTheEdge s{spec.objects[0], render_phantom(spec), {}};
  InitialMeshSpec ms;
  ms.max_deviation_mm = 0;
  ms.tangential_jitter = 0;
  ms.flip_fraction = 0;
  s.mesh = initial_mesh(s.truth, ms);
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.psf.automatic = false;
  keep = std::make_unique<ScaleSpaceEdgeDetector>(s.volume, p);
  detector_out = keep.get();
  keep->apply(s.mesh);
  return s;
}

// Moves every `stride`-th vertex and its first neighbour towards each other, each
// `fraction` of the way, onto the true surface: the needles ED leaves where two search lines
// end next to each other. Returns the first vertex of each pair.
std::vector<int> make_needles(Mesh& m, const Ellipsoid& truth, int stride, double fraction) {
  std::vector<int> moved;
  std::vector<char> touched(m.n_vertices(), 0);
  for (std::size_t i = 0; i < m.n_vertices(); i += stride) {
    const VertexHandle v(static_cast<int>(i));
    const VertexHandle w = *m.vv_range(v).begin();
    if (touched[i] || touched[w.idx()]) continue;
    touched[i] = touched[w.idx()] = 1;
    const Vec3 a = m.point(v), b = m.point(w);
    for (const auto& [u, p] :
         {std::pair{v, a + (b - a) * fraction}, std::pair{w, b + (a - b) * fraction}}) {
      m.set_point(u, truth.centre + normalized(p - truth.centre) * truth.semi_axes.x);
      m.ed_position(u) = m.point(u);
    }
    moved.push_back(static_cast<int>(i));
  }
  return moved;
}

int triangles_below(const Mesh& m, double angle) {
  int n = 0;
  for (const auto& t : m.triangles())
    n += triangle_quality(m.position(t[0]), m.position(t[1]), m.position(t[2])).min_angle_deg <
         angle;
  return n;
}

}  // namespace

TEST(AngleRepair, NeedlesOnASphereAreMendedOnTheEdge) {
  const ScaleSpaceEdgeDetector* ed = nullptr;
  std::unique_ptr<ScaleSpaceEdgeDetector> keep;
  SphereOnTheEdge s = sphere_on_the_edge(ed, keep);
  const double placed = refine::testing::vertex_error(s.mesh, s.truth).max_abs;
  make_needles(s.mesh, s.truth, 9, FRACTION);
  const std::vector<Vec3> start = s.mesh.positions();
  const int below = triangles_below(s.mesh, 20);
  ASSERT_GT(below, 20);
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  std::printf("under 20 deg: %d -> %d; %d collapses, %d moves\n", r.below_before, r.below_after,
              r.collapses, r.moves);
  EXPECT_EQ(r.below_before, below);
  EXPECT_EQ(r.below_after, triangles_below(s.mesh, 20));
  EXPECT_GT(r.collapses + r.moves, 0);
  EXPECT_LE(r.below_after, below / 10);
  EXPECT_NO_THROW(validate_mesh(s.mesh, "repaired"));
  EXPECT_EQ(summarize_topology(s.mesh).genus, 0);
  EXPECT_EQ(count_self_intersections(s.mesh), 0);
  // On the edge still: every vertex as close to the sphere as ED put the clean mesh.
  const auto err = refine::testing::vertex_error(s.mesh, s.truth);
  std::printf("max |d| %.4f mm (ED alone %.4f), mean %.4f\n", err.max_abs, placed, err.mean_abs);
  EXPECT_LE(err.max_abs, std::max(2 * placed, 0.02));
}

TEST(AngleRepair, VerticesThatMustStayDoNotMove) {
  const ScaleSpaceEdgeDetector* ed = nullptr;
  std::unique_ptr<ScaleSpaceEdgeDetector> keep;
  SphereOnTheEdge s = sphere_on_the_edge(ed, keep);
  const std::vector<int> moved = make_needles(s.mesh, s.truth, 9, FRACTION);
  // Every needle's moved vertex and its ring: on a scan cap, or on a fitted thin wall.
  std::vector<char> fixed(s.mesh.n_vertices(), 0);
  for (std::size_t k = 0; k < moved.size(); ++k) {
    const VertexHandle v(moved[k]);
    for (const VertexHandle w : s.mesh.vv_range(v)) {
      fixed[w.idx()] = 1;
      for (const VertexHandle x : s.mesh.vv_range(w)) fixed[x.idx()] = 1;
    }
  }
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    if (!fixed[i]) continue;
    const VertexHandle v(static_cast<int>(i));
    if (i % 2) {
      s.mesh.set_on_scan_cap(v, true);
    } else {
      s.mesh.edge_status(v) = EdgeStatus::ThinWall;
    }
  }
  const Mesh before = s.mesh;
  const std::vector<Vec3> start = s.mesh.positions();
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  EXPECT_GT(r.below_before, 0);
  EXPECT_EQ(r.collapses, 0);
  ASSERT_EQ(s.mesh.n_vertices(), before.n_vertices());
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    if (fixed[i]) {
      EXPECT_EQ(s.mesh.position(i), before.position(i)) << "vertex " << i;
    }
  }
}

TEST(AngleRepair, NoVertexEndsFartherThanDFromWhereTheEdStartedIt) {
  const ScaleSpaceEdgeDetector* ed = nullptr;
  std::unique_ptr<ScaleSpaceEdgeDetector> keep;
  SphereOnTheEdge s = sphere_on_the_edge(ed, keep);
  make_needles(s.mesh, s.truth, 9, FRACTION);
  // Pretend the ED started every vertex D away along its radius: any further move would
  // break the bound, so the repair may only move vertices back towards their starts.
  std::vector<Vec3> start = s.mesh.positions();
  const double D = ed->params().max_distance_mm;
  for (Vec3& q : start) q = q + normalized(q - s.truth.centre) * D;
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  // Vertex numbers change when collapses are collected; a property follows each vertex
  // (0 on a vertex a split made, whose start is its edge's midpoint).
  OpenMesh::VPropHandleT<int> number;
  s.mesh.add_property(number);
  for (const VertexHandle v : s.mesh.vertices()) s.mesh.property(number, v) = v.idx() + 1;
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  EXPECT_GT(r.below_before, 0);
  int checked = 0;
  for (const VertexHandle v : s.mesh.vertices()) {
    const int k = s.mesh.property(number, v) - 1;
    if (k < 0) continue;
    ++checked;
    EXPECT_LE(norm(s.mesh.point(v) - start[k]), D * (1 + 1e-12)) << "vertex " << k;
  }
  EXPECT_GE(checked, static_cast<int>(s.mesh.n_vertices()) - r.splits);
}
