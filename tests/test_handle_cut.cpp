// Cutting thin handles (handle_cut.h): issue 11's decimated ch2 surface, whose needles lay on
// tubes with three edges around.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_index.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/handle_cut.h"
#include "refine/phantom/phantom.h"
#include "refine/protocol/protocol.h"
#include "refine/quality/quality.h"
#include "test_support.h"

using namespace refine;

namespace {

double ring_perimeter(double r) {
  return 3 * std::sqrt(3.0) * r;
}

void expect_closed_manifold(const Mesh& m, int genus) {
  const TriangleSoup soup = m.to_soup();
  EXPECT_NO_THROW(validate_mesh(soup, "cut mesh"));
  const TopologySummary t = summarize_topology(soup);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, genus);
  EXPECT_EQ(t.boundary_loops, 0);
  EXPECT_EQ(count_self_intersections(m), 0);
}

}  // namespace

TEST(HandleCut, FindsEachLoopOfThreeEdgesThatIsNoTriangleOnceShortestFirst) {
  const Mesh m = Mesh::from_soup(refine::testing::three_edge_torus(24, 1.5, 1.0), "torus");
  // Every ring is such a loop; the length picks the thin ones.
  EXPECT_EQ(thin_handle_loops(m, 100).size(), 24u);
  const auto thin = thin_handle_loops(m, ring_perimeter(1.0) * 1.001);
  ASSERT_EQ(thin.size(), 1u);
  EXPECT_EQ(thin[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_TRUE(thin_handle_loops(m, ring_perimeter(1.0) * 0.999).empty());
  const auto all = thin_handle_loops(m, 100);
  for (std::size_t k = 1; k < all.size(); ++k) {
    auto length = [&](const std::array<int, 3>& l) {
      return norm(m.position(l[0]) - m.position(l[1])) + norm(m.position(l[1]) - m.position(l[2])) +
             norm(m.position(l[2]) - m.position(l[0]));
    };
    EXPECT_LE(length(all[k - 1]), length(all[k]));
  }
}

TEST(HandleCut, CutsAHandleOnceAndClosesBothEndsOfItsTube) {
  for (const bool with_index : {false, true}) {
    Mesh m = Mesh::from_soup(refine::testing::three_edge_torus(24, 1.5, 1.5), "torus");
    // Before any cut every ring runs round the handle.
    EXPECT_TRUE(has_thin_handle_to_cut(m, 100));
    const int vertices = static_cast<int>(m.n_vertices());
    TriangleIndex index(m.positions(), m.triangles());
    const HandleCutStats s = cut_thin_handles(m, 100, with_index ? &index : nullptr);
    m.garbage_collection();
    // The first cut leaves a tube closed at both ends, whose rings then part the surface.
    EXPECT_EQ(s.cut, 1);
    EXPECT_EQ(s.not_handles, 23);
    EXPECT_EQ(m.handles_cut(), 1);
    EXPECT_EQ(static_cast<int>(m.n_vertices()), vertices + 3);
    EXPECT_EQ(s.copies.size(), 3u);
    expect_closed_manifold(m, 0);
    EXPECT_FALSE(has_thin_handle_to_cut(m, 100));
  }
}

TEST(HandleCut, LeavesTheRingOfAVertexOfValenceThree) {
  TriangleSoup sphere = refine::testing::sphere_soup({0, 0, 0}, 10, 1);
  // A vertex in the middle of a triangle: its ring is a loop of three edges.
  const Triangle t = sphere.triangles[0];
  const Vec3 mid =
      (sphere.positions[t[0]] + sphere.positions[t[1]] + sphere.positions[t[2]]) * (1.0 / 3) * 1.01;
  const int c = static_cast<int>(sphere.positions.size());
  sphere.positions.push_back(mid);
  sphere.triangles[0] = {t[0], t[1], c};
  sphere.triangles.push_back({t[1], t[2], c});
  sphere.triangles.push_back({t[2], t[0], c});
  Mesh m = Mesh::from_soup(sphere, "sphere");
  ASSERT_EQ(thin_handle_loops(m, 100).size(), 1u);
  EXPECT_FALSE(has_thin_handle_to_cut(m, 100));
  const HandleCutStats s = cut_thin_handles(m, 100, nullptr);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.not_handles, 1);
  EXPECT_EQ(m.handles_cut(), 0);
  EXPECT_EQ(m.n_faces(), sphere.triangles.size());
}

TEST(HandleCut, DoesNotCutWhereTheClosedEndsWouldCrossTheMesh) {
  TriangleSoup torus = refine::testing::three_edge_torus(24, 1.5, 1.0);
  // A small triangle inside the tube along its axis past ring 0 (x = 10, y = 0, the axis along
  // y there): clear of the tube, whose faces are 0.5 mm from the axis, but in the way of the
  // triangle that closes the side towards ring 1 (its corners move about 0.5 mm along y).
  const int n = static_cast<int>(torus.positions.size());
  torus.positions.push_back({10.0, 0.1, -0.25});
  torus.positions.push_back({10.0, 0.9, -0.25});
  torus.positions.push_back({10.0, 0.5, 0.3});
  torus.triangles.push_back({n, n + 1, n + 2});
  Mesh m = Mesh::from_soup(torus, "torus and a triangle inside it");
  ASSERT_EQ(count_self_intersections(m), 0);
  const double thin = ring_perimeter(1.0) * 1.001;
  TriangleIndex index(m.positions(), m.triangles());
  EXPECT_FALSE(has_thin_handle_to_cut(m, thin));
  const HandleCutStats s = cut_thin_handles(m, thin, &index);
  EXPECT_EQ(s.cut, 0);
  EXPECT_EQ(s.refused_crossing, 1);
  EXPECT_EQ(count_self_intersections(m), 0);
  // Without the triangle in the way the same handle is cut.
  Mesh clear = Mesh::from_soup(refine::testing::three_edge_torus(24, 1.5, 1.0), "torus");
  TriangleIndex clear_index(clear.positions(), clear.triangles());
  EXPECT_TRUE(has_thin_handle_to_cut(clear, thin));
  EXPECT_EQ(cut_thin_handles(clear, thin, &clear_index).cut, 1);
}

TEST(HandleCut, CutsOnlyLoopsAtTrianglesUnderTheAngleAsked) {
  Mesh m = Mesh::from_soup(refine::testing::three_edge_torus(24, 1.5, 1.5), "torus");
  // The torus's triangles are long across the tube's 2.6 mm ring edges: about 1.7 by 2.6 mm.
  double smallest = 180;
  for (const FaceHandle f : m.faces()) {
    const Triangle t = m.triangle(f);
    smallest = std::min(smallest,
                        smallest_angle_deg(m.position(t[0]), m.position(t[1]), m.position(t[2])));
  }
  const std::vector<char> none = corners_of_triangles_under(m, smallest * 0.99);
  const std::vector<char> all = corners_of_triangles_under(m, smallest * 1.01);
  EXPECT_TRUE(thin_handle_loops(m, 100, &none).empty());
  EXPECT_EQ(thin_handle_loops(m, 100, &all).size(), 24u);
  EXPECT_EQ(cut_thin_handles(m, 100, nullptr, &none).cut, 0);
  EXPECT_EQ(cut_thin_handles(m, 100, nullptr, &all).cut, 1);
}

TEST(HandleCut, VerticesNearTheBoundaryAreThoseWithinTheRingsAsked) {
  TriangleSoup torus = refine::testing::three_edge_torus(24, 1.5, 1.5);
  torus.triangles.erase(torus.triangles.begin());  // a hole at ring 0: corners 0, 3, 4
  const Mesh m = Mesh::from_soup(torus, "torus with a hole");
  auto count = [](const std::vector<char>& at) { return std::count(at.begin(), at.end(), 1); };
  const std::vector<char> rim = vertices_near_boundary(m, 0);
  EXPECT_EQ(count(rim), 3);
  EXPECT_TRUE(rim[0] && rim[3] && rim[4]);
  // One ring further: the rim and every neighbour of it.
  const std::vector<char> near = vertices_near_boundary(m, 1);
  int expected = 0;
  for (VertexHandle v : m.vertices()) {
    bool next_to_rim = rim[v.idx()];
    for (VertexHandle w : m.vv_range(v)) next_to_rim = next_to_rim || rim[w.idx()];
    expected += next_to_rim;
    EXPECT_EQ(near[v.idx()] != 0, next_to_rim) << v.idx();
  }
  EXPECT_EQ(count(near), expected);
  EXPECT_GT(expected, 3);
}

// The index a cut keeps up to date answers as one built afresh from the cut mesh: a small
// triangle piercing each face that the cut changed or made is seen to cross it by both, and
// one piercing a face the cut removed (where it was) is seen by both or by neither.
TEST(HandleCut, TheIndexFollowsTheCut) {
  // Ring 0 is the thinnest, so it is the loop cut.
  Mesh m = Mesh::from_soup(refine::testing::three_edge_torus(24, 1.5, 1.0), "torus");
  std::vector<std::array<Vec3, 3>> around_loop;  // the faces at ring 0, before the cut
  for (const FaceHandle f : m.faces()) {
    const Triangle t = m.triangle(f);
    if (t[0] < 3 || t[1] < 3 || t[2] < 3)
      around_loop.push_back({m.position(t[0]), m.position(t[1]), m.position(t[2])});
  }
  TriangleIndex index(m.positions(), m.triangles());
  const HandleCutStats s = cut_thin_handles(m, 100, &index);
  ASSERT_EQ(s.cut, 1);
  for (const auto& [copy, original] : s.copies) ASSERT_LT(original, 3);
  TriangleIndex fresh(m.positions(), m.triangles());
  const int n = static_cast<int>(m.n_vertices());
  // A probe through the middle of the triangle (a, b, c), corners numbered past the mesh's.
  auto pierces = [&](const Vec3& a, const Vec3& b, const Vec3& c, TriangleIndex& in) {
    const Vec3 centre = (a + b + c) * (1.0 / 3);
    const Vec3 normal = normalized(cross(b - a, c - a)) * 0.05;
    const Vec3 along = normalized(b - a) * 0.05;
    in.move_vertex(n, centre + normal);
    in.move_vertex(n + 1, centre - normal + along);
    in.move_vertex(n + 2, centre - normal - along);
    return in.crosses_any(Triangle{n, n + 1, n + 2}, {});
  };
  int probed = 0;
  for (const FaceHandle f : m.faces()) {
    const Triangle t = m.triangle(f);
    bool moved = false;  // a corner is a copy or a loop vertex
    for (const int c : t) moved = moved || c >= n - 3 || c < 3;
    if (!moved) continue;
    const Vec3 a = m.position(t[0]), b = m.position(t[1]), c = m.position(t[2]);
    EXPECT_TRUE(pierces(a, b, c, fresh)) << "face " << f.idx();
    EXPECT_TRUE(pierces(a, b, c, index)) << "face " << f.idx();
    ++probed;
  }
  // The caps, both sides' faces around the loop: 2 + 2 x 6.
  EXPECT_GE(probed, 14);
  for (const auto& [a, b, c] : around_loop)
    EXPECT_EQ(pierces(a, b, c, index), pierces(a, b, c, fresh));
}

namespace {

// The protocol on a thin torus (tube radius 1.5 voxels) from its mesh of three edges round the
// tube, to a smallest angle no mesh of it reaches (a plateau that misses it), with edges of 6
// mm: RM's collapses keep the tube at three edges round (at 3 mm its splits and swaps make it
// a tube of four and more, and nothing is there to cut).
ProtocolResult thin_torus_run(bool cut_where_needed, double min_angle_deg) {
  PhantomSpec spec;
  spec.size = {40, 40, 20};
  spec.psf_sigma_mm = 0.5;
  Torus t;
  t.centre = {19.5, 19.5, 9.5};
  t.major_radius = 10;
  t.minor_radius = 1.5;
  spec.tori = {t};
  const Volume v = render_phantom(spec);
  TriangleSoup soup = refine::testing::three_edge_torus(24, 1.5, 1.5);
  for (Vec3& p : soup.positions) p += t.centre;
  const Mesh initial = Mesh::from_soup(soup, "thin torus");
  EdgeDetectorParams ep;
  ep.max_distance_mm = 1.5;
  const ScaleSpaceEdgeDetector ed(v, ep);
  ProtocolParams pp;
  pp.target_quality = 0.8;
  pp.target_min_angle_deg = min_angle_deg;
  pp.target_edge_mm = 6;
  pp.smoothing = SmoothingKind::Tangential;
  pp.cut_handles_where_needed = cut_where_needed;
  return run_protocol(initial, ed, pp);
}

}  // namespace

// Its three-edge tube keeps the smallest angle under 39 degrees (38.5 at the plateau; 36.6
// on the phantom before its PSF blurred the object ahead of the voxels); cut, the rest reaches
// 39. 55 degrees no mesh of it reaches.
TEST(HandleCut, APlateauThatMissesTheMinAngleCutsTheThinHandleAndTheRunGoesOn) {
  const ProtocolResult cut = thin_torus_run(true, 39);
  EXPECT_TRUE(cut.target_reached) << cut.stop_reason;
  EXPECT_EQ(cut.mesh.handles_cut(), 1);
  int in_rows = 0, cycles_after = 0;
  for (const StepRow& row : cut.rows) {
    in_rows += row.handles_cut;
    cycles_after += in_rows > 0 && row.operation == "ED";
  }
  EXPECT_EQ(in_rows, 1);
  EXPECT_GE(cycles_after, 1);  // the run went on after the cut
  refine::testing::expect_sound(cut, "cut", 0);
  // Kept: the same run without the rule ends on the torus's own topology, short of 39 (38.5:
  // a margin of half a degree).
  const ProtocolResult kept = thin_torus_run(false, 39);
  EXPECT_FALSE(kept.target_reached);
  EXPECT_EQ(kept.mesh.handles_cut(), 0);
  for (const StepRow& row : kept.rows) EXPECT_EQ(row.handles_cut, 0);
  refine::testing::expect_sound(kept, "kept", 1);
}

TEST(HandleCut, ARunThatMissesItsTargetsAllTheSameWritesTheMeshBeforeTheCuts) {
  const ProtocolResult r = thin_torus_run(true, 55);
  EXPECT_FALSE(r.target_reached);
  int in_rows = 0;
  for (const StepRow& row : r.rows) in_rows += row.handles_cut;
  EXPECT_GE(in_rows, 1);  // cut on the way
  EXPECT_EQ(r.mesh.handles_cut(), 0);
  EXPECT_NE(r.stop_reason.find("the best mesh before the cuts is written"), std::string::npos)
      << r.stop_reason;
  refine::testing::expect_sound(r, "missed", 1);
}

// With nothing to cut (a ball, genus 0), the rule changes nothing: the same rows and mesh.
TEST(HandleCut, ARunWithNoHandleIsTheSameWithTheRuleOnOrOff) {
  PhantomSpec spec;
  spec.size = {40, 40, 40};
  spec.psf_sigma_mm = 1;
  Ellipsoid ball;
  ball.centre = {19.5, 19.5, 19.5};
  ball.semi_axes = {11, 11, 11};
  spec.objects = {ball};
  ProtocolParams pp;
  pp.target_quality = 0.8;
  pp.target_min_angle_deg = 55;  // missed: a plateau
  pp.target_edge_mm = 4;
  pp.smoothing = SmoothingKind::Tangential;
  pp.cut_handles_where_needed = true;
  const ProtocolResult on = refine::testing::run_protocol_on_phantom(spec, 2, pp).result;
  pp.cut_handles_where_needed = false;
  const ProtocolResult off = refine::testing::run_protocol_on_phantom(spec, 2, pp).result;
  EXPECT_EQ(on.stop_reason, off.stop_reason);
  ASSERT_EQ(on.rows.size(), off.rows.size());
  EXPECT_EQ(on.mesh.positions(), off.mesh.positions());
  EXPECT_EQ(on.mesh.handles_cut(), 0);
}
