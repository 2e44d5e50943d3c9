// Initial meshes from a threshold (marching tetrahedra): always closed, oriented 2-manifolds.
#include <gtest/gtest.h>

#include <cmath>

#include "refine/mesh/isosurface.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/phantom/phantom.h"
#include "refine/protocol/mesh_from_scan.h"
#include "refine/protocol/protocol.h"
#include "test_support.h"

using namespace refine;

TEST(Isosurface, PaperSphereAtHalfContrast) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  const TriangleSoup m = isosurface(v, 50);
  ASSERT_NO_THROW(validate_mesh(m, "isosurface"));
  const auto topo = summarize_topology(m);
  EXPECT_TRUE(topo.closed());
  EXPECT_EQ(topo.components, 1);
  EXPECT_EQ(topo.genus, 0);
  const auto e = refine::testing::vertex_error(m, spec.objects[0]);
  std::printf("iso-surface at 50: %zu vertices, mean |d| %.4f max %.4f voxel\n", m.positions.size(),
              e.mean_abs, e.max_abs);
  // Linear interpolation of partial-volume data along the tetrahedra's long diagonals: an
  // initial mesh, for ED to correct.
  EXPECT_LT(e.mean_abs, 0.1);
  EXPECT_LT(e.max_abs, 0.5);
  // Outward normals: the signed volume is positive.
  double volume6 = 0;
  for (const auto& t : m.triangles)
    volume6 += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
  EXPECT_NEAR(volume6 / 6, 4.0 / 3 * M_PI * std::pow(12.5, 3), 0.02 * 8181);
}

TEST(Isosurface, RandomVoxelsGiveManifoldsEvenWhereMarchingCubesIsAmbiguous) {
  // Random binary voxels are full of the diagonal contacts that pinch marching cubes.
  Volume v({12, 11, 10}, {0.9, 1.1, 1.3}, {5, -3, 2}, identity3());
  std::uint64_t state = 12345;
  for (float& x : v.data()) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    x = (state >> 33) % 2 ? 1.0f : 0.0f;
  }
  TriangleSoup m = isosurface(v, 0.5);
  EXPECT_NO_THROW(validate_mesh(m, "random voxels"));
  EXPECT_TRUE(summarize_topology(m).closed());
  TriangleSoup largest = m;
  const int dropped = keep_largest_component(largest);
  EXPECT_EQ(summarize_topology(largest).components, 1);
  EXPECT_EQ(dropped, summarize_topology(m).components - 1);
  EXPECT_NO_THROW(validate_mesh(largest, "largest component"));
  // Dark-inside selection is the complement: the same surfaces, reversed.
  const TriangleSoup below = isosurface(v, 0.5, true);
  EXPECT_NO_THROW(validate_mesh(below, "inside below"));
}

TEST(Isosurface, FlippedDirectionStillFacesOutward) {
  PhantomSpec spec = paper_sphere_spec();
  spec.direction = Mat3{{{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  spec.objects[0].centre = Volume(spec.size, spec.spacing, spec.origin, spec.direction)
                               .index_to_world({49.5, 49.5, 49.5});
  const Volume v = render_phantom(spec);
  const TriangleSoup m = isosurface(v, 50);
  ASSERT_NO_THROW(validate_mesh(m, "flipped"));
  double volume6 = 0;
  for (const auto& t : m.triangles)
    volume6 += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
  EXPECT_GT(volume6, 0);
}

TEST(Isosurface, FromThresholdToBothTargetsWithTheAccuracyOfAGivenMesh) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  ScanMeshParams sp;
  sp.threshold = 50;
  sp.target_edge_mm = 2;
  const Mesh initial = mesh_from_threshold(v, sp);
  ASSERT_NO_THROW(validate_mesh(initial, "from threshold"));
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(v, ep);
  ProtocolParams pp;
  pp.target_quality = 0.95;
  pp.target_min_angle_deg = 30;
  pp.target_edge_mm = 2;
  pp.smoothing = SmoothingKind::Tangential;
  const auto r = run_protocol(initial, ed, pp);
  EXPECT_TRUE(r.target_reached) << r.stop_reason;
  refine::testing::expect_sound(r, "from threshold");
  // The accuracy ED reaches from the phantom's poor given mesh (test_edge_detector: 0.0018).
  ProtocolParams given = pp;
  const auto from_mesh = refine::testing::run_protocol_on_phantom(spec, 3, given);
  const double err = refine::testing::vertex_error(r.mesh, spec.objects[0]).mean_abs;
  const double err_given =
      refine::testing::vertex_error(from_mesh.result.mesh, spec.objects[0]).mean_abs;
  std::printf(
      "from threshold: %zu vertices, q %.4f, min angle %.2f, |d| %.4f voxel (from a "
      "given mesh %.4f)\n",
      r.mesh.n_vertices(), r.final_quality.q_area.mean, r.final_quality.min_angle_deg.min, err,
      err_given);
  EXPECT_LE(err, 0.0027);  // measured 0.0018, as from the given mesh; 1.5x
}

// Issue 15: the first coarsening pass runs without crossing checks and is counted once. Two
// lenses less than a voxel apart: their facing sheets cross after it, untangling separates
// them, and the surface is as sound as with the checks (and without untangling, made again
// with them). One lens: nothing crosses, nothing is made twice.
TEST(Isosurface, AnUncheckedFirstPassThatCrossesIsUntangledOrMadeAgain) {
  auto coarsen = [](double gap, bool untangle_first_pass, ScanMeshStats& stats) {
    PhantomSpec spec;
    spec.size = {48, 48, 40};
    Ellipsoid a, b;  // two lenses, one on the other, `gap` apart at their centres
    a.semi_axes = b.semi_axes = {20, 20, 6};
    a.centre = {23.5, 23.5, 19.5 - 6 - gap / 2};
    b.centre = {23.5, 23.5, 19.5 + 6 + gap / 2};
    spec.objects = {a, b};
    if (gap > 100) {  // one lens at the centre
      a.centre.z = 19.5;
      spec.objects = {a};
    }
    const Volume v = render_phantom(spec);
    ScanMeshParams sp;
    sp.threshold = 50;
    sp.target_edge_mm = 2;
    sp.keep_all_components = true;
    sp.untangle_first_pass = untangle_first_pass;
    return mesh_from_threshold(v, sp, &stats);
  };
  // Which gaps cross after the unchecked pass is a matter of where its collapses fall (0.4 voxel
  // gave 2 pairs and 0.2, 0.6, 0.9 none, until RM merged valence-3 vertices into a neighbour):
  // the first of a few gaps that does is taken, and one must.
  double crossing_gap = 0;
  ScanMeshStats untangled;
  Mesh untangled_mesh;
  for (const double gap : {0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0}) {
    untangled_mesh = coarsen(gap, true, untangled);
    std::printf("gap %.1f voxel: %d pairs crossed after the unchecked pass\n", gap,
                untangled.first_pass_crossings);
    if (untangled.first_pass_crossings > 0) {
      crossing_gap = gap;
      break;
    }
  }
  ASSERT_GT(crossing_gap, 0) << "no gap made the unchecked pass cross: the test tests nothing";
  for (const bool untangle : {true, false}) {
    ScanMeshStats s = untangled;
    const Mesh m = untangle ? untangled_mesh : coarsen(crossing_gap, untangle, s);
    std::printf(
        "untangle %d: %d pairs crossed after the unchecked pass; checked again %d; %zu "
        "vertices\n",
        untangle, s.first_pass_crossings, s.first_pass_checked, m.n_vertices());
    EXPECT_GT(s.first_pass_crossings, 0);
    EXPECT_EQ(s.first_pass_checked, !untangle);
    EXPECT_EQ(s.first_pass_crossings_left, 0);
    EXPECT_EQ(count_self_intersections(m), 0);
    ASSERT_NO_THROW(validate_mesh(m, "two lenses"));
  }
  ScanMeshStats one;
  const Mesh lens = coarsen(1000, true, one);
  EXPECT_EQ(one.first_pass_crossings, 0);
  EXPECT_FALSE(one.first_pass_checked);
  EXPECT_EQ(count_self_intersections(lens), 0);
}
