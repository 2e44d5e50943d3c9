#pragma once
// After ED in a remeshing run with a smallest-angle target. ED moves each vertex along its
// own search line; where those lines converge or part (tips, thin walls, sulci) it leaves
// needles (one edge far shorter than the others) and caps (one angle near 180 degrees). The
// next smoothing removes them and the next ED makes new ones, so every cycle ends with a few
// triangles far under the target (ch2 from a threshold: under 1 degree after ED, 3 after
// S_T). This pass mends the triangles under the target where
// they are, on the edge. Up to three rounds of:
//  * splits: a bad triangle's longest edge, when RM would split it too (over 4/3 of the
//    target), at the edge the detector finds from its midpoint (searched from D);
//  * collapses: a needle's short edge (under half the target) at the edge found from its
//    midpoint (or the midpoint, where either end is off the edge), with RM's guards widened
//    (see angle_repair.cpp) and only when the ring's smallest angle rises;
//  * moves: each vertex of a triangle still under the target goes where a compass search in
//    its tangent plane maximises its ring's smallest angle (the full way, a half or a
//    quarter), located again from there at the scale of that move.
// A vertex the ED put on an edge must be found on an edge again (one held back by the
// crossing guard, or left off the edge, moves as it is). No change folds a triangle (60
// degrees from the ring's normal, or further than it was), makes triangles cross, or leaves a
// vertex farther than D from where the ED started it (a split's from its edge's midpoint).
// Vertices on the open boundary, on a scan cap or on a fitted thin wall stay. ES, which
// follows, swaps what is left (its angle rule).
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class Mesh;
class ScaleSpaceEdgeDetector;

struct AngleRepairParams {
  double min_angle_deg = 0;   // triangles under this are mended (> 0)
  double target_edge_mm = 0;  // the remeshing's target edge length (> 0)
  int rounds = 3;             // of splits, collapses and moves
  bool prevent_crossings = true;
};

struct AngleRepairStats {
  int below_before = 0, below_after = 0;  // triangles under the target
  int splits = 0, collapses = 0, moves = 0;
};

// `ed_start`: each vertex's position before the ED, by vertex number.
AngleRepairStats repair_small_angles(Mesh& mesh, const ScaleSpaceEdgeDetector& detector,
                                     const std::vector<Vec3>& ed_start,
                                     const AngleRepairParams& params);

}  // namespace refine
