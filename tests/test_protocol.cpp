// The ED/ES/S protocol on the paper's phantoms: the figures of issue 4.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "refine/core/errors.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/protocol/protocol.h"
#include "test_support.h"

using namespace refine;
using refine::testing::expect_sound;
using refine::testing::vertex_error;

namespace {

using Outcome = refine::testing::PhantomRun;

Outcome run(const PhantomSpec& spec, double quality, double D = 3) {
  ProtocolParams pp;
  pp.target_quality = quality;
  return refine::testing::run_protocol_on_phantom(spec, D, pp);
}

// An ellipsoid on a 0.8 x 0.8 x 2 mm grid with a non-zero origin.
PhantomSpec anisotropic_ellipsoid_spec() {
  PhantomSpec spec;
  spec.size = {80, 80, 40};
  spec.spacing = {0.8, 0.8, 2.0};
  spec.origin = {-31.7, 12.25, 100.5};
  Ellipsoid e;
  e.centre = Volume(spec.size, spec.spacing, spec.origin, spec.direction)
                 .index_to_world({39.5, 39.5, 19.5});
  e.semi_axes = {18, 13, 24};
  spec.objects = {e};
  return spec;
}

// The paper's sphere and its initial mesh, D = 3, through an explicit step sequence; `tune`
// may set more of the parameters, knowing the initial mesh.
ProtocolResult run_steps_on_paper_sphere(
    const std::string& steps,
    const std::function<void(const Mesh&, ProtocolParams&)>& tune = nullptr) {
  const Volume v = render_phantom(paper_sphere_spec());
  const Mesh initial = initial_mesh(paper_sphere_spec().objects[0], {});
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(v, ep);
  ProtocolParams pp;
  pp.explicit_steps = parse_steps(steps);
  if (tune) tune(initial, pp);
  return run_protocol(initial, ed, pp);
}

}  // namespace

TEST(Protocol, ReachesQualityOnThePaperSphereKeepingAccuracy) {
  const PhantomSpec spec = paper_sphere_spec();
  const Outcome o = run(spec, 0.9);
  const auto& r = o.result;
  EXPECT_TRUE(r.target_reached) << r.stop_reason;
  EXPECT_LT(r.initial_quality.q_area.mean, 0.8);
  EXPECT_LT(r.initial_quality.min_angle_deg.min, 10);
  EXPECT_GE(r.final_quality.q_area.mean, 0.9);
  EXPECT_GE(r.final_quality.min_angle_deg.mean, 20);
  EXPECT_EQ(r.rows.back().operation, "ES");
  EXPECT_EQ(r.rows[r.rows.size() - 2].operation, "ED");
  expect_sound(r, "clean");
  const double final_err = vertex_error(r.mesh, spec.objects[0]).mean_abs;
  std::printf("clean: q %.4f, mean min angle %.2f, |d| %.4f (ED alone %.4f)\n",
              r.final_quality.q_area.mean, r.final_quality.min_angle_deg.mean, final_err,
              o.ed_only_mean_abs);
  EXPECT_LE(final_err, 0.0027);  // measured 0.0018 (ED alone 0.0017); 1.5x
}

TEST(Protocol, ReachesDefaultQualityOnNoisySpheres) {
  // Measured |d| 0.0058 and 0.0261 voxel (ED alone 0.0058, 0.0267; seeded noise); 1.5x.
  for (const auto& [noise, limit] : {std::pair{2.0, 0.0087}, std::pair{10.0, 0.04}}) {
    PhantomSpec spec = paper_sphere_spec();
    spec.noise_sigma = noise;
    const Outcome o = run(spec, 0.8);
    EXPECT_TRUE(o.result.target_reached) << noise << ": " << o.result.stop_reason;
    expect_sound(o.result, "noisy");
    const double err = vertex_error(o.result.mesh, spec.objects[0]).mean_abs;
    std::printf("noise %.0f: |d| %.4f (ED alone %.4f)\n", noise, err, o.ed_only_mean_abs);
    EXPECT_LE(err, limit);
  }
}

TEST(Protocol, ReachesDefaultQualityOnAnisotropicEllipsoid) {
  const PhantomSpec spec = anisotropic_ellipsoid_spec();
  const Outcome o = run(spec, 0.8, 4);
  EXPECT_TRUE(o.result.target_reached) << o.result.stop_reason;
  expect_sound(o.result, "ellipsoid");
}

TEST(Protocol, UnreachableTargetStopsHonestlyWithTheBestMesh) {
  const Outcome o = run(paper_sphere_spec(), 0.99);
  EXPECT_FALSE(o.result.target_reached);
  EXPECT_FALSE(o.result.stop_reason.empty());
  double best = 0;
  for (const auto& row : o.result.rows)
    if (row.operation == "ES") best = std::max(best, row.mean_q_area);
  EXPECT_NEAR(o.result.final_quality.q_area.mean, best, 1e-12);
  expect_sound(o.result, "plateau");
}

// A target met after the first ES stops at once, a reachable one at the cycle end that met it:
// either way the mesh written is the working one, which the protocol no longer copies out.
TEST(Protocol, TheMeshWrittenIsTheLastCycleEndWhenItMeetsTheTarget) {
  for (const double target : {0.5, 0.8}) {
    const Outcome o = run(paper_sphere_spec(), target);
    ASSERT_TRUE(o.result.target_reached) << target << ": " << o.result.stop_reason;
    const StepRow& last = o.result.rows.back();
    EXPECT_EQ(last.operation, "ES");
    if (target == 0.5) {
      EXPECT_EQ(o.result.rows.size(), 3u);  // initial, ED, ES
    }
    EXPECT_NEAR(o.result.final_quality.q_area.mean, last.mean_q_area, 1e-12) << target;
    EXPECT_EQ(static_cast<int>(o.result.mesh.n_vertices()), last.vertices) << target;
    expect_sound(o.result, "cycle end");
  }
}

TEST(Protocol, ExplicitStepsRunExactly) {
  const auto r = run_steps_on_paper_sphere("ED, es,S,SL,ED");
  ASSERT_EQ(r.rows.size(), 6u);
  EXPECT_EQ(r.rows[1].operation, "ED");
  EXPECT_EQ(r.rows[2].operation, "ES");
  EXPECT_EQ(r.rows[3].operation, "S_C");
  EXPECT_EQ(r.rows[4].operation, "S_L");
  EXPECT_GT(r.rows[2].swaps, 0);
  EXPECT_THROW(parse_steps("ED,XX"), InvalidParameter);
}

TEST(Protocol, ResultDoesNotDependOnThreadCount) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  const Mesh initial = initial_mesh(spec.objects[0], {});
  Mesh out[2];
  for (int k = 0; k < 2; ++k) {
    EdgeDetectorParams ep;
    ep.max_distance_mm = 3;
    ep.threads = k + 1;
    const ScaleSpaceEdgeDetector ed(v, ep);
    ProtocolParams pp;
    pp.threads = k + 1;
    out[k] = run_protocol(initial, ed, pp).mesh;
  }
  ASSERT_EQ(out[0].n_vertices(), out[1].n_vertices());
  for (std::size_t i = 0; i < out[0].n_vertices(); ++i)
    EXPECT_EQ(norm(out[0].position(i) - out[1].position(i)), 0.0);
  EXPECT_EQ(out[0].triangles(), out[1].triangles());
}

// The releasing variant empties the input once copied and gives the same result.
TEST(Protocol, ReleasingTheInputGivesTheSameResultAndEmptiesIt) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  const Mesh initial = initial_mesh(spec.objects[0], {});
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(v, ep);
  const ProtocolParams pp;
  const ProtocolResult kept = run_protocol(initial, ed, pp);
  Mesh input = initial;
  const ProtocolResult released = run_protocol_releasing_input(input, ed, pp);
  EXPECT_EQ(input.n_vertices(), 0u);
  EXPECT_EQ(input.n_faces(), 0u);
  EXPECT_EQ(released.initial_topology.vertices, static_cast<int>(initial.n_vertices()));
  EXPECT_EQ(released.initial_quality.q_area.mean, kept.initial_quality.q_area.mean);
  ASSERT_EQ(released.mesh.n_vertices(), kept.mesh.n_vertices());
  for (std::size_t i = 0; i < kept.mesh.n_vertices(); ++i)
    EXPECT_EQ(norm(released.mesh.position(i) - kept.mesh.position(i)), 0.0);
  EXPECT_EQ(released.mesh.triangles(), kept.mesh.triangles());
}

// A mesh much coarser than D (edges of 8 mm, D = 3 mm): smoothing moves reach the travel
// budget, each vertex stops at it, the cycle ends and ED brings them back; no move exceeds D.
TEST(Protocol, CoarseMeshImprovesWithinTheTravelBudget) {
  const PhantomSpec spec = paper_sphere_spec();
  InitialMeshSpec ms;
  ms.subdivisions = 1;
  ms.max_deviation_mm = 2;
  const Mesh initial = initial_mesh(spec.objects[0], ms);
  const Volume v = render_phantom(spec);
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(v, ep);
  ProtocolParams pp;
  pp.target_quality = 0.8;
  const auto r = run_protocol(initial, ed, pp);
  ASSERT_LT(r.initial_quality.q_area.mean, 0.8);
  EXPECT_TRUE(r.target_reached) << r.stop_reason;
  for (const auto& row : r.rows) EXPECT_LE(row.max_move_mm, 3 + 1e-9) << row.operation;
  int smoothing = 0;
  for (const auto& row : r.rows) smoothing += row.operation == "S_C";
  EXPECT_GT(smoothing, 0);
  expect_sound(r, "coarse");
}

// Issue 15: an ED after smoothing starts each vertex's capture at the scale of its motion
// since the last ED, not at D. The same step sequence with and without it must end as
// accurate (mean within 0.002 voxel, the worst vertex within 0.01) with as many unbracketed
// vertices, on a noisy sphere, on an anisotropic ellipsoid where the coarse scales span 2 mm
// voxels, and on a long thin ellipsoid from a coarse jittered mesh after 30 tangential
// smoothing steps (which carry vertices 2 mm off the surface while they slide 1.5 mm along
// it); the first ED (nothing placed yet) always starts at D.
TEST(Protocol, RedetectionAtTheScaleOfMotionKeepsAccuracy) {
  PhantomSpec sphere = paper_sphere_spec();
  sphere.noise_sigma = 5;
  PhantomSpec ellipsoid = anisotropic_ellipsoid_spec();
  ellipsoid.noise_sigma = 3;
  PhantomSpec needle = paper_sphere_spec();
  needle.objects[0].semi_axes = {35, 7, 7};
  needle.noise_sigma = 5;
  InitialMeshSpec coarse;
  coarse.subdivisions = 2;
  coarse.tangential_jitter = 0.45;
  coarse.seed = 3;
  std::string slide = "ED,ES";
  for (int i = 0; i < 30; ++i) slide += ",ST";
  slide += ",ED";
  struct Case {
    const char* name;
    PhantomSpec spec;
    double d;
    InitialMeshSpec mesh;
    std::string steps;
  };
  const std::string smooth = "ED,ES,S,S,ED,ES,ST,ST,ST,ED";
  for (const Case& c :
       {Case{"sphere", sphere, 3.0, {}, smooth}, Case{"ellipsoid", ellipsoid, 4.0, {}, smooth},
        Case{"needle", needle, 4.0, coarse, slide}}) {
    SCOPED_TRACE(c.name);
    const Volume v = render_phantom(c.spec);
    InitialMeshSpec ms = c.mesh;
    ms.max_deviation_mm = c.d;
    const Mesh initial = initial_mesh(c.spec.objects[0], ms);
    refine::testing::SurfaceError err[2];
    int unbracketed[2];
    for (int motion_scale = 0; motion_scale < 2; ++motion_scale) {
      EdgeDetectorParams ep;
      ep.max_distance_mm = c.d;
      ep.redetect_at_motion_scale = motion_scale == 1;
      const ScaleSpaceEdgeDetector ed(v, ep);
      ProtocolParams pp;
      pp.explicit_steps = parse_steps(c.steps);
      const auto r = run_protocol(initial, ed, pp);
      std::vector<const StepRow*> eds;
      for (const auto& row : r.rows)
        if (row.operation == "ED") eds.push_back(&row);
      ASSERT_GE(eds.size(), 2u);
      EXPECT_EQ(eds[0]->motion_scale_starts, 0);
      const int n = static_cast<int>(r.mesh.n_vertices());
      // Once placed, most vertices start at their motion's scale (the held-back and the few
      // whose window held no maximum start from D again). The needle's vertices slid too far
      // for most of them, and its stress sequence (no protocol would smooth 30 times without
      // ED) is not expected to end sound.
      const bool stress = c.steps == slide;
      for (std::size_t k = 1; k < eds.size() && !stress; ++k)
        EXPECT_EQ(eds[k]->motion_scale_starts > n / 2, motion_scale == 1)
            << eds[k]->motion_scale_starts;
      err[motion_scale] = vertex_error(r.mesh, c.spec.objects[0]);
      unbracketed[motion_scale] = eds.back()->edge_status.unbracketed;
      if (!stress) expect_sound(r, c.name);
    }
    const double voxel = std::max({c.spec.spacing.x, c.spec.spacing.y, c.spec.spacing.z});
    std::printf(
        "%s: mean |d| from D %.5f, at the motion's scale %.5f voxel; max %.4f, %.4f; "
        "unbracketed %d, %d\n",
        c.name, err[0].mean_abs / voxel, err[1].mean_abs / voxel, err[0].max_abs / voxel,
        err[1].max_abs / voxel, unbracketed[0], unbracketed[1]);
    // Measured: the means equal to 1e-5 voxel, the maxima to 2e-4. The margins let about ten
    // vertices (of 642 and more) land at the worst error elsewhere, and the maximum move by
    // a twentieth of the sphere's worst vertex.
    EXPECT_LE(std::abs(err[1].mean_abs - err[0].mean_abs), 0.0003 * voxel);
    EXPECT_LE(err[1].max_abs, err[0].max_abs + 0.001 * voxel);
    EXPECT_EQ(unbracketed[1], unbracketed[0]);
  }
}

// With remeshing and an angle target, the ES step right after an ED repairs the angles again
// (on this sphere the ED leaves too many triangles under the target for its own repair, the
// swaps bring them under the limit) and counts what it did in its row.
TEST(Protocol, TheSwapsAfterAnEdAreFollowedByAnAngleRepairThatTheirRowCounts) {
  const auto r = run_steps_on_paper_sphere("ED,ES", [](const Mesh& initial, ProtocolParams& pp) {
    pp.target_edge_mm = measure_quality(initial, 1).edge_mm.mean;
    pp.target_min_angle_deg = 20;
  });
  ASSERT_EQ(r.rows.size(), 3u);
  const StepRow &detected = r.rows[1], &swapped = r.rows[2];
  std::printf("ED row: %d vertices, repair %d/%d/%d; ES row: %d vertices, repair %d/%d/%d\n",
              detected.vertices, detected.angle_repair_splits, detected.angle_repair_collapses,
              detected.angle_repair_moves, swapped.vertices, swapped.angle_repair_splits,
              swapped.angle_repair_collapses, swapped.angle_repair_moves);
  EXPECT_GT(swapped.angle_repair_collapses + swapped.angle_repair_moves, 0);
  EXPECT_EQ(swapped.vertices,
            detected.vertices + swapped.angle_repair_splits - swapped.angle_repair_collapses);
  EXPECT_GT(swapped.min_angle_deg, detected.min_angle_deg);
  EXPECT_NO_THROW(validate_mesh(r.mesh, "repaired after ES"));
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
}
