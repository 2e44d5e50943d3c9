// The angle repair after ED (angle_repair.h): needles and caps that ED leaves where search
// lines converge are mended on the edge, and nothing that must stay moves.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <utility>

#include "refine/core/closest_point.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/angle_repair.h"
#include "refine/ops/edge_collapse.h"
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
  std::unique_ptr<ScaleSpaceEdgeDetector> detector;
  double placed = 0;  // the largest distance ED left a vertex from the sphere (mm)
};

// The paper's sphere, its clean icosphere put on the edge by one ED: every vertex found.
SphereOnTheEdge sphere_on_the_edge() {
  const PhantomSpec spec = paper_sphere_spec();
  SphereOnTheEdge s{spec.objects[0], render_phantom(spec), {}, nullptr};
  InitialMeshSpec ms;
  ms.max_deviation_mm = 0;
  ms.tangential_jitter = 0;
  ms.flip_fraction = 0;
  ms.subdivisions = 4;
  s.mesh = initial_mesh(s.truth, ms);
  EdgeDetectorParams p;
  p.max_distance_mm = 3;
  p.psf.automatic = false;
  s.detector = std::make_unique<ScaleSpaceEdgeDetector>(s.volume, p);
  s.detector->apply(s.mesh);
  s.placed = refine::testing::vertex_error(s.mesh, s.truth).max_abs;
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

// Moves every `stride`-th vertex 90 % of the way to the middle of the opposite edge of one of
// its triangles, onto the true surface: caps, with an angle near 180 degrees, and no short
// edge to collapse.
void make_caps(Mesh& m, const Ellipsoid& truth, int stride, int offset) {
  std::vector<char> touched(m.n_vertices(), 0);
  for (std::size_t i = offset; i < m.n_vertices(); i += stride) {
    const VertexHandle v(static_cast<int>(i));
    bool near = touched[i];
    for (const VertexHandle w : m.vv_range(v)) near = near || touched[w.idx()];
    if (near) continue;
    touched[i] = 1;
    for (const VertexHandle w : m.vv_range(v)) touched[w.idx()] = 1;
    const HalfedgeHandle h = m.next_halfedge_handle(*m.voh_range(v).begin());
    const Vec3 mid = (m.point(m.from_vertex_handle(h)) + m.point(m.to_vertex_handle(h))) * 0.5;
    const Vec3 p = m.point(v) + (mid - m.point(v)) * 0.9;
    m.set_point(v, truth.centre + normalized(p - truth.centre) * truth.semi_axes.x);
    m.ed_position(v) = m.point(v);
  }
}

// Needles and caps far apart, under 5 % of the triangles: what one ED leaves in a good mesh.
void spoil(SphereOnTheEdge& s) {
  make_needles(s.mesh, s.truth, 60, 0.4);
  make_caps(s.mesh, s.truth, 60, 30);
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
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  const double placed = s.placed;
  spoil(s);
  std::vector<Vec3> start = s.mesh.positions();
  const int below = triangles_below(s.mesh, 20);
  ASSERT_GT(below, 20);
  ASSERT_LT(below, 0.05 * static_cast<double>(s.mesh.n_faces()));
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
  EXPECT_LE(err.max_abs, placed + 0.005);
}

TEST(AngleRepair, SplitsPutTheirNewVertexOnTheEdge) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  const double placed = s.placed;
  spoil(s);
  const std::size_t vertices = s.mesh.n_vertices();
  AngleRepairParams p;
  p.min_angle_deg = 20;
  // Half the mesh's edge: every bad triangle's longest edge is one RM would split.
  p.target_edge_mm = 0.5 * mean_edge_length(s.mesh);
  std::vector<Vec3> start = s.mesh.positions();
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  std::printf("%d splits, %d collapses, %d moves; under 20 deg %d -> %d\n", r.splits, r.collapses,
              r.moves, r.below_before, r.below_after);
  EXPECT_GT(r.splits, 10);
  EXPECT_EQ(s.mesh.n_vertices(), vertices + r.splits - r.collapses);
  EXPECT_LT(r.below_after, r.below_before / 4);
  EXPECT_NO_THROW(validate_mesh(s.mesh, "repaired"));
  EXPECT_EQ(count_self_intersections(s.mesh), 0);
  EXPECT_LE(refine::testing::vertex_error(s.mesh, s.truth).max_abs, placed + 0.005);
  // Every vertex placed on the edge knows where: a later ED starts at the scale of its motion.
  for (const VertexHandle v : s.mesh.vertices()) {
    if (!on_an_edge(s.mesh.edge_status(v))) continue;
    EXPECT_EQ(s.mesh.ed_position(v), s.mesh.point(v)) << "vertex " << v.idx();
  }
}

// Vertex numbers change when collapses are collected; a property follows each vertex.
OpenMesh::VPropHandleT<int> number_vertices(Mesh& m) {
  OpenMesh::VPropHandleT<int> number;
  m.add_property(number);
  for (const VertexHandle v : m.vertices()) m.property(number, v) = v.idx();
  return number;
}

TEST(AngleRepair, VerticesThatMustStayDoNotMove) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  const std::vector<int> moved = make_needles(s.mesh, s.truth, 60, 0.4);
  // Every needle's moved vertex and two rings around it: on a scan cap, or on a fitted thin
  // wall.
  std::vector<char> fixed(s.mesh.n_vertices(), 0);
  for (std::size_t k = 0; k < moved.size(); ++k) {
    const VertexHandle v(moved[k]);
    for (const VertexHandle w : s.mesh.vv_range(v)) {
      fixed[w.idx()] = 1;
      for (const VertexHandle x : s.mesh.vv_range(w)) fixed[x.idx()] = 1;
    }
  }
  int caps = 0;
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    if (!fixed[i]) continue;
    const VertexHandle v(static_cast<int>(i));
    if (i % 2) {
      s.mesh.set_on_scan_cap(v, true);
      ++caps;
    } else if (i % 4 == 0) {
      s.mesh.edge_status(v) = EdgeStatus::ThinWall;
    } else {  // a wall fit clamped at D
      s.mesh.edge_status(v) = EdgeStatus::CaptureLimit;
      s.mesh.wall_thickness_mm(v) = 1.5;
    }
  }
  const Mesh before = s.mesh;
  const auto number = number_vertices(s.mesh);
  std::vector<Vec3> start = s.mesh.positions();
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  std::printf("under 20 deg %d -> %d, %d collapses\n", r.below_before, r.below_after, r.collapses);
  EXPECT_GT(r.below_before, 0);
  // A needle between a cap's vertex and a wall's: the wall's merges into the cap's, which
  // stays where it is.
  EXPECT_GT(r.collapses, 0);
  EXPECT_LT(r.below_after, r.below_before);
  EXPECT_EQ(count_self_intersections(s.mesh), 0);
  int caps_left = 0;
  for (const VertexHandle v : s.mesh.vertices()) {
    const int k = s.mesh.property(number, v);
    if (!fixed[k]) continue;
    caps_left += k % 2;
    EXPECT_EQ(s.mesh.point(v), before.position(k)) << "vertex " << k;
    // A wall's vertex that a merge kept keeps its own fit.
    const VertexHandle was(k);
    EXPECT_EQ(s.mesh.edge_status(v), before.edge_status(was)) << "vertex " << k;
    EXPECT_EQ(std::isnan(s.mesh.wall_thickness_mm(v)), std::isnan(before.wall_thickness_mm(was)));
    if (!std::isnan(before.wall_thickness_mm(was))) {
      EXPECT_EQ(s.mesh.wall_thickness_mm(v), before.wall_thickness_mm(was)) << "vertex " << k;
    }
  }
  EXPECT_EQ(caps_left, caps);  // a scan cap's vertex is never merged away
}

// A vertex off the edge (merged at a midpoint: its state reset) on a spike, its ring's
// triangles needles: no place in the tangent plane helps, its ring's centroid does. The ring
// is pinned (a scan cap), so that no collapse or split mends the spike instead.
TEST(AngleRepair, AVertexOffTheEdgeOnASpikeGoesToItsRingsCentroid) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const VertexHandle tip(0);
  Vec3 centroid{0, 0, 0};
  int n = 0;
  for (const VertexHandle w : s.mesh.vv_range(tip)) {
    centroid = centroid + s.mesh.point(w), ++n;
    s.mesh.set_on_scan_cap(w, true);
  }
  centroid = centroid * (1.0 / n);
  const double edge = mean_edge_length(s.mesh);
  const Vec3 out = normalized(s.mesh.point(tip) - s.truth.centre);
  const double height = 4 * edge;
  s.mesh.set_point(tip, s.mesh.point(tip) + out * height);
  s.mesh.reset_vertex_state(tip);
  ASSERT_GE(triangles_below(s.mesh, 20), n);
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = 2 * edge;  // nothing RM would split
  std::vector<Vec3> start = s.mesh.positions();
  const AngleRepairStats r = repair_small_angles(s.mesh, *s.detector, start, p);
  std::printf("spike %.2f mm: under 20 deg %d -> %d, %d moves, %d collapses\n", height,
              r.below_before, r.below_after, r.moves, r.collapses);
  EXPECT_EQ(r.below_after, 0);
  EXPECT_EQ(r.collapses, 0);
  EXPECT_EQ(s.mesh.n_vertices(), start.size());
  // Toward the centroid (the full way is beyond D here: half of it).
  EXPECT_LT(norm(s.mesh.point(tip) - centroid), 0.6 * height);
  EXPECT_LE(norm(s.mesh.point(tip) - start[tip.idx()]), s.detector->params().max_distance_mm);
  EXPECT_EQ(count_self_intersections(s.mesh), 0);
}

// Where the detector finds no edge near a tangential move's place (here: the mesh put 2.5 mm
// outside the sphere, its vertices still marked as found), the move goes all the same,
// within a tenth of a voxel length of the vertex's ring.
TEST(AngleRepair, WithoutAnEdgeToFindMovesStayWithinATenthOfAVoxelOfTheSurface) {
  SphereOnTheEdge s = sphere_on_the_edge();
  make_caps(s.mesh, s.truth, 60, 30);
  for (const VertexHandle v : s.mesh.vertices()) {
    const Vec3 q = s.mesh.point(v);
    s.mesh.set_point(v, q + normalized(q - s.truth.centre) * 2.5);
  }
  const ScaleSpaceEdgeDetector& ed = *s.detector;
  const Mesh before = s.mesh;
  const auto number = number_vertices(s.mesh);
  AngleRepairParams p;
  p.min_angle_deg = 20;
  // Half the mesh's edge: no edge short enough to collapse, and no split finds an edge.
  p.target_edge_mm = 0.5 * mean_edge_length(s.mesh);
  std::vector<Vec3> start = s.mesh.positions();
  const AngleRepairStats r = repair_small_angles(s.mesh, ed, start, p);
  std::printf("caps: under 20 deg %d -> %d, %d moves, %d collapses, %d splits\n", r.below_before,
              r.below_after, r.moves, r.collapses, r.splits);
  EXPECT_EQ(r.collapses + r.splits, 0);
  EXPECT_GT(r.moves, 0);
  EXPECT_LT(r.below_after, r.below_before / 2);
  const double tolerance = 0.1 * ed.voxel_length_mm();
  for (const VertexHandle v : s.mesh.vertices()) {
    const int k = s.mesh.property(number, v);
    const Vec3 q = s.mesh.point(v);
    if (q == before.position(k)) continue;
    // The place the ED found stays recorded: the next ED starts at the scale of the motion.
    EXPECT_EQ(s.mesh.edge_status(v), before.edge_status(VertexHandle(k))) << "vertex " << k;
    EXPECT_EQ(s.mesh.ed_position(v), before.ed_position(VertexHandle(k))) << "vertex " << k;
    double d = std::numeric_limits<double>::infinity();
    for (const FaceHandle f : before.vf_range(VertexHandle(k))) {
      const Triangle t = before.triangle(f);
      d = std::min(
          d, norm(q - closest_point_on_triangle(q, before.position(t[0]), before.position(t[1]),
                                                before.position(t[2]))));
    }
    EXPECT_LE(d, tolerance * (1 + 1e-9)) << "vertex " << k;
  }
}

TEST(AngleRepair, NoVertexEndsFartherThanDFromWhereTheEdStartedIt) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  make_needles(s.mesh, s.truth, 60, 0.4);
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
  const std::vector<Vec3> original = start;
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  EXPECT_GT(r.below_before, 0);
  EXPECT_GT(r.collapses, 0);  // so that vertices were renumbered
  // The starts come back by the repaired mesh's vertex numbers, for a repair that follows.
  ASSERT_EQ(start.size(), s.mesh.n_vertices());
  int checked = 0;
  for (const VertexHandle v : s.mesh.vertices()) {
    const int k = s.mesh.property(number, v) - 1;
    if (k < 0) continue;
    ++checked;
    EXPECT_LE(norm(s.mesh.point(v) - original[k]), D * (1 + 1e-12)) << "vertex " << k;
    EXPECT_EQ(start[v.idx()], original[k]) << "vertex " << k;
  }
  EXPECT_GE(checked, static_cast<int>(s.mesh.n_vertices()) - r.splits);
}

// Where the merged vertex may not go to the midpoint (here: beyond D from where the ED started
// either end), a needle still goes by merging one end into the other, which stays where it
// is with its state.
TEST(AngleRepair, ANeedleMergesIntoAnEndWhereTheMidpointIsBeyondD) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  const std::vector<int> pairs = make_needles(s.mesh, s.truth, 60, 0.4);
  const double D = ed->params().max_distance_mm;
  std::vector<Vec3> start = s.mesh.positions();
  std::vector<int> partner(s.mesh.n_vertices(), -1);
  for (const int i : pairs) {
    const VertexHandle a(i), b = *s.mesh.vv_range(a).begin();
    partner[a.idx()] = b.idx(), partner[b.idx()] = a.idx();
    // Each end's start 0.99 D beyond it, away from the other: the midpoint is beyond D of both.
    start[a.idx()] = s.mesh.point(a) + normalized(s.mesh.point(a) - s.mesh.point(b)) * (0.99 * D);
    start[b.idx()] = s.mesh.point(b) + normalized(s.mesh.point(b) - s.mesh.point(a)) * (0.99 * D);
  }
  const Mesh before = s.mesh;
  const auto number = number_vertices(s.mesh);
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  std::vector<char> survives(before.n_vertices(), 0);
  for (const VertexHandle v : s.mesh.vertices()) survives[s.mesh.property(number, v)] = 1;
  int merged = 0;
  for (const VertexHandle v : s.mesh.vertices()) {
    const int k = s.mesh.property(number, v);
    if (partner[k] < 0 || survives[partner[k]]) continue;
    ++merged;  // its partner merged into it: it stayed where it was, with its state
    EXPECT_EQ(s.mesh.point(v), before.position(k)) << "vertex " << k;
    EXPECT_EQ(s.mesh.edge_status(v), before.edge_status(VertexHandle(k))) << "vertex " << k;
  }
  std::printf("%zu needles: %d merged into an end; %d collapses, under 20 deg %d -> %d\n",
              pairs.size(), merged, r.collapses, r.below_before, r.below_after);
  EXPECT_GE(merged, static_cast<int>(pairs.size()) / 2);
  EXPECT_EQ(count_self_intersections(s.mesh), 0);
}

TEST(AngleRepair, APoorMeshIsLeftToTheProtocol) {
  SphereOnTheEdge s = sphere_on_the_edge();
  const ScaleSpaceEdgeDetector* ed = s.detector.get();
  make_needles(s.mesh, s.truth, 3, 0.4);
  const Mesh before = s.mesh;
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(s.mesh);
  std::vector<Vec3> start = s.mesh.positions();
  const AngleRepairStats r = repair_small_angles(s.mesh, *ed, start, p);
  // Over 5 % of the triangles (and over 100) under the target: RM, ES and smoothing's work.
  EXPECT_GT(r.below_before, 100);
  EXPECT_GT(r.below_before, 0.05 * static_cast<double>(s.mesh.n_faces()));
  EXPECT_EQ(r.below_after, r.below_before);
  EXPECT_EQ(r.splits + r.collapses + r.moves, 0);
  EXPECT_EQ(s.mesh.positions(), before.positions());
}

namespace {

// The sphere cut open below its top (whole triangles above 0.6 of its height removed).
TriangleSoup open_sphere_soup(const SphereOnTheEdge& s) {
  TriangleSoup soup = s.mesh.to_soup();
  const double cut = s.truth.centre.z + 0.6 * s.truth.semi_axes.z;
  std::vector<Triangle> kept;
  for (const Triangle& t : soup.triangles)
    if (std::max({soup.positions[t[0]].z, soup.positions[t[1]].z, soup.positions[t[2]].z}) < cut)
      kept.push_back(t);
  soup.triangles = kept;
  remove_unreferenced_vertices(soup);
  return soup;
}

}  // namespace

// The sphere cut open below its top: boundary vertices may not leave the boundary's course
// (smoothing them would shrink it), so a needle on a boundary edge goes by collapsing that edge
// along the boundary, each merged vertex kept where one of the two was.
TEST(AngleRepair, NeedlesOnTheOpenBoundaryAreCollapsedAlongIt) {
  SphereOnTheEdge s = sphere_on_the_edge();
  TriangleSoup soup = open_sphere_soup(s);
  Mesh open = Mesh::from_soup(soup, "open sphere");
  // Every fourth edge along the boundary loop shortened to a fifth of its length, along
  // itself.
  HalfedgeHandle first;
  for (const HalfedgeHandle h : open.halfedges())
    if (open.is_boundary(h)) first = h;
  ASSERT_TRUE(first.is_valid());
  int needles = 0, k = 0;
  HalfedgeHandle h = first;
  do {
    if (k++ % 4 == 0) {
      const VertexHandle a = open.from_vertex_handle(h), b = open.to_vertex_handle(h);
      const Vec3 pa = open.point(a), pb = open.point(b);
      open.set_point(a, pa + (pb - pa) * 0.4);
      open.set_point(b, pb + (pa - pb) * 0.4);
      ++needles;
    }
    h = open.next_halfedge_handle(h);
  } while (h != first);
  std::vector<Vec3> boundary_before;
  for (const VertexHandle v : open.vertices())
    if (open.is_boundary(v)) boundary_before.push_back(open.point(v));
  const int below = triangles_below(open, 20);
  ASSERT_GT(needles, 5);
  ASSERT_GE(below, needles);
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(open);
  std::vector<Vec3> start = open.positions();
  const AngleRepairStats r = repair_small_angles(open, *s.detector, start, p);
  std::printf("%d boundary needles: under 20 deg %d -> %d, %d collapses\n", needles, r.below_before,
              r.below_after, r.collapses);
  EXPECT_GE(r.collapses, needles / 2);  // the others end at corners, mended by moves
  EXPECT_LE(r.below_after, below / 4);
  EXPECT_NO_THROW(validate_mesh(open, "repaired"));
  EXPECT_EQ(count_self_intersections(open), 0);
  const TopologySummary topo = summarize_topology(open);
  EXPECT_EQ(topo.components, 1);
  EXPECT_GT(topo.boundary_edges, 0);
  for (const VertexHandle v : open.vertices()) {
    if (!open.is_boundary(v)) continue;
    const bool was_there = std::find(boundary_before.begin(), boundary_before.end(),
                                     open.point(v)) != boundary_before.end();
    EXPECT_TRUE(was_there) << "boundary vertex " << v.idx() << " moved";
  }
}

// A spike on the open boundary: a boundary vertex in one triangle whose angle there is 3
// degrees. No triangulation that keeps it meets a 20-degree target, and it is a corner, so the
// boundary needles' rule never removes it: the repair merges it into a neighbour, which stays,
// and the triangle goes with it.
TEST(AngleRepair, ASpikeOfTheOpenBoundaryGoesWithItsTriangle) {
  SphereOnTheEdge s = sphere_on_the_edge();
  TriangleSoup soup = open_sphere_soup(s);
  const Mesh open = Mesh::from_soup(soup, "open sphere");
  HalfedgeHandle edge;  // a boundary halfedge a -> b, outside its edge's one triangle
  for (const HalfedgeHandle h : open.halfedges())
    if (open.is_boundary(h)) edge = h;
  ASSERT_TRUE(edge.is_valid());
  const int a = open.from_vertex_handle(edge).idx(), b = open.to_vertex_handle(edge).idx();
  const HalfedgeHandle inner = open.opposite_halfedge_handle(edge);
  const Vec3 across = open.point(open.to_vertex_handle(open.next_halfedge_handle(inner)));
  const Vec3 pa = soup.positions[a], pb = soup.positions[b], mid = (pa + pb) * 0.5;
  const Vec3 along = normalized(pb - pa);
  Vec3 out = mid - across;
  out = normalized(out - along * dot(out, along));
  // Leaning along the rim, half an edge out: 3.2 degrees at the tip, and a, where the rim runs
  // on towards the tip, is no corner (the repair must not drag a out to the tip instead).
  const double length = norm(pb - pa);
  const Vec3 tip = mid + along * (3 * length) + out * (0.5 * length);
  soup.positions.push_back(tip);
  soup.triangles.push_back({a, b, static_cast<int>(soup.positions.size()) - 1});
  Mesh spiked = Mesh::from_soup(soup, "open sphere with a spike");
  ASSERT_EQ(summarize_topology(spiked.to_soup()).boundary_loops, 1);
  std::vector<Vec3> boundary_before;
  for (const VertexHandle v : spiked.vertices())
    if (spiked.is_boundary(v)) boundary_before.push_back(spiked.point(v));
  AngleRepairParams p;
  p.min_angle_deg = 20;
  p.target_edge_mm = mean_edge_length(open);
  std::vector<Vec3> start = spiked.positions();
  const AngleRepairStats r = repair_small_angles(spiked, *s.detector, start, p);
  EXPECT_GE(r.collapses, 1);
  EXPECT_NO_THROW(validate_mesh(spiked, "repaired"));
  const auto& positions = spiked.positions();
  EXPECT_EQ(std::find(positions.begin(), positions.end(), tip), positions.end())
      << "the spike's tip is still there";
  EXPECT_EQ(spiked.n_vertices(), open.n_vertices());
  for (const VertexHandle v : spiked.vertices()) {
    if (!spiked.is_boundary(v)) continue;
    EXPECT_NE(std::find(boundary_before.begin(), boundary_before.end(), spiked.point(v)),
              boundary_before.end())
        << "boundary vertex " << v.idx() << " moved";
  }
  EXPECT_EQ(summarize_topology(spiked.to_soup()).boundary_loops, 1);
}

// A vertex inside a triangle of the mesh (valence 3), on the edge and a tenth of an edge off
// the triangle's centroid: its three triangles share out the triangle's angles, so no place of
// it meets a 30-degree target (the bench's 512^3 scene was held at 29.4 degrees by one for
// cycles). The repair merges it into a neighbour, which stays: the triangle is as it was
// before the vertex, and no other vertex moves. Fails when valence-3 vertices are only moved.
TEST(AngleRepair, AVertexOfValenceThreeMergesIntoANeighbour) {
  SphereOnTheEdge s = sphere_on_the_edge();
  TriangleSoup soup = s.mesh.to_soup();
  const std::size_t original = soup.positions.size();
  std::vector<char> touched(original, 0);
  int inserted = 0;
  for (std::size_t f = 0; f < soup.triangles.size(); f += 97) {
    const Triangle t = soup.triangles[f];
    if (touched[t[0]] || touched[t[1]] || touched[t[2]]) continue;
    for (const int c : t) touched[c] = 1;
    const Vec3 a = soup.positions[t[0]], b = soup.positions[t[1]], c = soup.positions[t[2]];
    const Vec3 centroid = (a + b + c) / 3.0;
    const Vec3 p = centroid + normalized((a + b) * 0.5 - centroid) * (0.1 * norm(b - a));
    refine::testing::insert_vertex_in_triangle(
        soup, f, s.truth.centre + normalized(p - s.truth.centre) * s.truth.semi_axes.x);
    ++inserted;
  }
  ASSERT_GE(inserted, 10);
  Mesh m = Mesh::from_soup(soup, "sphere with vertices inside triangles");
  for (const VertexHandle v : m.vertices()) m.ed_position(v) = m.point(v);
  const int below = triangles_below(m, 30);
  ASSERT_GE(below, inserted);
  AngleRepairParams p;
  p.min_angle_deg = 30;
  p.target_edge_mm = mean_edge_length(s.mesh);
  std::vector<Vec3> start = m.positions();
  const AngleRepairStats r = repair_small_angles(m, *s.detector, start, p);
  std::printf("under 30 deg: %d -> %d; %d collapses, %d moves\n", r.below_before, r.below_after,
              r.collapses, r.moves);
  EXPECT_EQ(r.collapses, inserted);
  EXPECT_EQ(triangles_below(m, 30), 0);
  EXPECT_NO_THROW(validate_mesh(m, "repaired"));
  ASSERT_EQ(m.n_vertices(), original);
  for (const VertexHandle v : m.vertices())
    EXPECT_EQ(m.point(v), soup.positions[v.idx()]) << "vertex " << v.idx() << " moved";
}

// A boundary vertex pushed nearly half way along the rim towards a neighbour leaves
// narrow triangles around it; it may not go to its ring's centroid (the boundary would
// retreat), but it slides back along the rim, on one of its two boundary edges. Fails with
// boundary vertices pinned.
TEST(AngleRepair, AVertexOfTheOpenBoundarySlidesAlongIt) {
  SphereOnTheEdge s = sphere_on_the_edge();
  Mesh open = Mesh::from_soup(open_sphere_soup(s), "open sphere");
  // The straight-running boundary vertex with the longest edge ahead: sliding it back all the
  // way would take it farther than the slide's reach, which the test then sees bind.
  VertexHandle v;
  double longest = 0;
  for (const VertexHandle w : open.vertices()) {
    if (!open.is_boundary(w) || boundary_bend(open, w) >= 0.3) continue;
    const double l =
        norm(open.point(open.to_vertex_handle(open.halfedge_handle(w))) - open.point(w));
    if (l > longest) v = w, longest = l;
  }
  ASSERT_TRUE(v.is_valid());
  const HalfedgeHandle out = open.halfedge_handle(v);
  const Vec3 a = open.point(open.to_vertex_handle(out));
  const Vec3 b = open.point(open.from_vertex_handle(open.prev_halfedge_handle(out)));
  const Vec3 pushed = open.point(v) + (a - open.point(v)) * 0.45;
  open.set_point(v, pushed);
  auto ring_min_angle = [&] {
    double m = 180;
    for (const FaceHandle f : open.vf_range(v)) {
      std::array<Vec3, 3> c;
      int k = 0;
      for (const VertexHandle w : open.fv_range(f)) c[k++] = open.point(w);
      m = std::min(m, smallest_angle_deg(c[0], c[1], c[2]));
    }
    return m;
  };
  const double before = ring_min_angle();
  // A target the sphere's other triangles meet (a push short of a needle edge, which would be
  // collapsed instead).
  constexpr double kTarget = 40;
  ASSERT_LT(before, kTarget);
  std::vector<std::pair<Vec3, Vec3>> rim;  // the boundary's edges before the repair
  for (const HalfedgeHandle h : open.halfedges())
    if (open.is_boundary(h))
      rim.emplace_back(open.point(open.from_vertex_handle(h)),
                       open.point(open.to_vertex_handle(h)));
  AngleRepairParams p;
  p.min_angle_deg = kTarget;
  p.target_edge_mm = mean_edge_length(open);
  std::vector<Vec3> start = open.positions();
  const AngleRepairStats r = repair_small_angles(open, *s.detector, start, p);
  EXPECT_LE(r.below_before, 6);
  EXPECT_EQ(r.collapses, 0);
  EXPECT_GE(r.moves, 1);
  const Vec3 now = open.point(v);
  EXPECT_NE(now, pushed);
  // On the rim as it was: the edge to a, or the one to b.
  const double off = std::min(norm(now - closest_point_on_segment(now, pushed, a)),
                              norm(now - closest_point_on_segment(now, pushed, b)));
  EXPECT_LT(off, 1e-9);
  ASSERT_GT(0.45 * longest, 0.4 * p.target_edge_mm);             // the way back is beyond the reach
  EXPECT_LE(norm(now - pushed), 0.4 * p.target_edge_mm + 1e-9);  // the slide's reach
  EXPECT_GT(ring_min_angle(), before + 5);
  // Every boundary vertex that moved (a neighbour may slide too) is still on the rim's course:
  // this mesh has no ED state, so no slide is located again along the detector's search line.
  for (const VertexHandle w : open.vertices()) {
    if (!open.is_boundary(w)) continue;
    const Vec3 q = open.point(w);
    double d = std::numeric_limits<double>::infinity();
    for (const auto& [from, to] : rim)
      d = std::min(d, norm(q - closest_point_on_segment(q, from, to)));
    EXPECT_LT(d, 1e-9) << "boundary vertex " << w.idx() << " left the rim";
  }
  EXPECT_TRUE(open.is_boundary(v));
  EXPECT_NO_THROW(validate_mesh(open, "repaired"));
}

// The nearest point of a triangle, against a dense sampling of it, from points all around
// (each of the seven regions: corners, edges, face), and on degenerate triangles.
TEST(ClosestPoint, NearestPointOfATriangleMatchesSampling) {
  const std::array<std::array<Vec3, 3>, 4> triangles{{
      {{{0, 0, 0}, {2, 0, 0}, {0.5, 1.5, 0.3}}},
      {{{1, 1, 1}, {-1, 2, 0}, {0, -1, 2}}},
      {{{0, 0, 0}, {0, 0, 0}, {1, 1, 0}}},  // two corners equal
      {{{0, 0, 0}, {1, 0, 0}, {3, 0, 0}}},  // in a line
  }};
  const int n = 200;
  for (const auto& t : triangles) {
    std::vector<Vec3> samples;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j)
        samples.push_back(t[0] + (t[1] - t[0]) * (double(i) / n) + (t[2] - t[0]) * (double(j) / n));
    for (int k = 0; k < 125; ++k) {
      const Vec3 p{-2.0 + (k % 5), -2.0 + (k / 5 % 5), -2.0 + (k / 25)};
      const Vec3 q = closest_point_on_triangle(p, t[0], t[1], t[2]);
      ASSERT_TRUE(is_finite(q)) << k;
      double sampled = std::numeric_limits<double>::infinity();
      for (const Vec3& x : samples) sampled = std::min(sampled, norm(p - x));
      // Exact: never farther than the nearest sample, and the samples are 1/200 apart.
      EXPECT_LE(norm(p - q), sampled + 1e-12) << k;
      EXPECT_GE(norm(p - q), sampled - 0.02) << k;
    }
  }
}
