// ED and the crossing guard: the vertices the guard held back search again from their
// neighbours' new places (edge_detector_retry.cpp). On the strongly curved tips of an
// anisotropic ellipsoid, search lines from a rough mesh swap neighbours on the edge, and the
// guard alone held dozens of vertices, some 2-3 mm short. A vertex whose new edge point lies
// beyond D goes D towards it, and from the second round the placed neighbours of a vertex still
// held give way (they search again from their own ring's centroid, moving along the edge).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/ops/edge_detector.h"
#include "refine/phantom/anisotropic_scenes.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;

TEST(HeldBackRetry, TipVerticesAreReleasedOntoTheEdgeWithoutCrossings) {
  // The figure of issue 12 (refine-accuracy's ellipsoid): 30 x 20 x 12 mm on 0.8 x 0.8 x 2 mm,
  // rotated, from the poor initial mesh with deviations up to D = 4 mm.
  const PhantomSpec spec = ellipsoid_on_anisotropic_grid(0, 0, 0);
  const Ellipsoid& e = spec.objects[0];
  InitialMeshSpec ms;
  ms.subdivisions = 4;
  ms.max_deviation_mm = 4;
  const Volume v = render_phantom(spec);
  const Mesh initial = initial_mesh(e, ms);
  // Deviations of 4 mm against a 4.8 mm radius of curvature: the poor mesh itself crosses.
  const int crossings_before = count_self_intersections(initial);
  EdgeDetectorParams p;
  p.max_distance_mm = 4;
  p.psf.automatic = false;
  const ScaleSpaceEdgeDetector ed(v, p);
  Mesh m = initial;
  const EdgeDetectorStats s = ed.apply(m);
  p.threads = 1;
  Mesh serial = initial;
  ScaleSpaceEdgeDetector(v, p).apply(serial);
  const auto err = refine::testing::vertex_error(m, e);
  double travel = 0;
  int flagged = 0;
  int placed_elsewhere = 0, thread_differences = 0;
  for (std::size_t i = 0; i < m.n_vertices(); ++i) {
    const VertexHandle h(static_cast<int>(i));
    travel = std::max(travel, norm(m.position(i) - initial.position(i)));
    flagged += m.held_back(h);
    // A vertex counts as placed on the edge exactly when it is neither held nor elsewhere.
    const bool placed = on_an_edge(m.edge_status(h)) && !m.held_back(h);
    placed_elsewhere += placed != (norm(m.ed_position(h) - m.position(i)) == 0);
    thread_differences += !(norm(serial.position(i) - m.position(i)) == 0);
  }
  EXPECT_EQ(placed_elsewhere, 0);
  EXPECT_EQ(thread_differences, 0);
  std::printf(
      "released %d, held back %d, %d gave way; mean |d| %.4f mm, max %.3f; travel %.3f mm\n",
      s.released, s.held_back, s.gave_way, err.mean_abs, err.max_abs, travel);
  // Measured: all 55 released, none held, the worst vertex 0.141 mm off (68 released before
  // the shift beyond first order placed the tips; mean |d| 0.022 mm then). Without the retry all
  // 68 stay held, some 2-3 mm short (mean |d| 0.046 mm then); when the retry took only edge
  // points within D of the start, 4 stayed (3 of them 3 mm short of the -x tip, whose edge lay
  // 4.02-4.12 mm away: max 3.06 mm, mean 0.0255); with those moved D towards it but no
  // neighbour giving way, 2 stayed, 0.36 and 0.45 mm short.
  EXPECT_GE(s.released, 45);
  EXPECT_GT(s.gave_way, 0);
  EXPECT_LE(s.held_back, 1);
  EXPECT_EQ(flagged, s.held_back);
  EXPECT_LE(err.max_abs, 0.3);
  EXPECT_LE(err.mean_abs, 0.025);  // measured 0.0163 mm; 1.5x
  // Never worse than the input (measured: 3 crossing pairs before, 0 after).
  EXPECT_LE(count_self_intersections(m), crossings_before);
  EXPECT_LE(travel, p.max_distance_mm * (1 + 1e-9));
}
