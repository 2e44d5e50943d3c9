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
//  * collapses: a needle's short edge (under half the target, or under half the triangle's
//    longest edge: ED stretches needles in folds to twice the target and more; never over
//    4/5 of the target, the edge RM's collapses stop at), the way that leaves the highest
//    smallest angle around it: both ends to the edge found from the midpoint (or to the
//    midpoint), or one end into the other, which stays where it is with its state; with
//    RM's guards widened (no surviving triangle turned by over 45 degrees, no edge over 1.25
//    times the longest around or RM's split threshold) and only when the ring's smallest
//    angle rises. Where one end may not move, only the other merges into it; a fitted thin
//    wall's vertex may merge into a neighbour (the kept vertex keeps its own fit); on the
//    open boundary either end of a boundary edge may go (never a corner turning over 60
//    degrees, never a scan cap's vertex), so the boundary loses at most the corner of an
//    edge under 4/5 of the target; an inner vertex of valence 3 at a triangle under the target
//    (its three triangles' smallest angle is 30 degrees at best), whatever its edges' length,
//    merges into a neighbour, which stays, leaving the triangle over its three neighbours, when
//    that raises the smallest angle and the vertex is no tip (it stands off that triangle by at
//    most a tenth of its longest edge: edge_collapse.h);
//  * moves: each vertex of a triangle still under the target goes where a compass search in
//    its tangent plane maximises its ring's smallest angle (the full way, a half or a
//    quarter), located again from there at the scale of that move; where the detector finds
//    no edge there, it goes all the same if that is within 0.1 voxel length of its ring's
//    triangles (its state and the place the ED found kept). Where no such place helps and the
//    surface folds back at the vertex (a ring triangle turned over 90 degrees from the ring's
//    normal), or the vertex is off the edge anyway (merged at a midpoint, never found), it goes
//    toward its ring's centroid instead, its state reset, when that raises the smallest angle and
//    turns no more triangles against the ring's mean normal than before.
// A vertex the ED put on an edge and a move or split takes must be found on an edge again
// (one held back by the crossing guard, or left off the edge, moves as it is); a collapse
// whose midpoint has no edge near it leaves the merged vertex there, off the edge by the
// sagitta of an edge under 4/5 of the target, its state reset as after RM's collapses. A tangential
// move turns no triangle past 60 degrees from the ring's normal (or further than it was), a split
// none past 60 degrees from the triangle it replaces; no change makes triangles cross the rest of
// the mesh or leaves a vertex farther than D from where the ED started it (a split's from its
// edge's midpoint). The caller undoes the whole repair if the mesh crosses itself more after it (as
// RM's step). Vertices on a scan cap or on a fitted thin wall never move (some can be merged
// away, as above); a vertex of the open boundary where it runs on (no corner) moves only along
// it, up to half way along one of its two boundary edges, and never to its ring's centroid.
// ES, which follows, swaps
// what is left (its angle rule), and the protocol repairs again after it while that helps
// (step_runner.cpp), with the starts this function hands back.
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class Mesh;
class ScaleSpaceEdgeDetector;

struct AngleRepairParams {
  double min_angle_deg = 0;   // triangles under this are mended (> 0)
  double target_edge_mm = 0;  // the remeshing's target edge length (> 0)
  int rounds = 3;             // of splits, collapses and moves
  // A mesh with more triangles under the target than this fraction of all (and than
  // min_triangles_below) is left as it is: a poor mesh is what RM, ES and smoothing are for,
  // and mending it here costs as much as a remesh (a 256^3 phantom's first ED: 40k of 100k
  // triangles under 30 degrees, 14 s serial). The few that ED spoils in a good mesh are
  // mended (ch2 from its threshold: 2 % under 20 degrees after ED).
  double max_fraction_below = 0.05;
  int min_triangles_below = 100;
  bool prevent_crossings = true;
};

struct AngleRepairStats {
  int below_before = 0, below_after = 0;  // triangles under the target
  int splits = 0, collapses = 0, moves = 0;
  int unfolds = 0;  // of the moves, those to the ring's centroid where the surface folded back
  // The triangles left under the target, by what refused the last move of their corners: a
  // corner that must stay (a boundary corner, scan cap, thin wall), a crossing, the distance D, no
  // edge found at the new place, or no place that raises the ring's smallest angle.
  int left_pinned = 0, left_crossing = 0, left_capture = 0, left_off_edge = 0, left_no_gain = 0;
  bool undone = false;  // set by a caller that undid the repair (the mesh crossed itself more)
};

// The triangles under the target, and whether the repair would mend them (some, and not too
// many: max_fraction_below); repair_small_angles asks the same first.
struct AngleRepairNeed {
  int below = 0;
  bool mend = false;
};
AngleRepairNeed angle_repair_need(const Mesh& mesh, const AngleRepairParams& params);

// `ed_start`: each vertex's position before the ED, by vertex number; on return, the same for
// the mesh's vertices after the repair (renumbered where collapses removed some; a split's
// vertex starts at its edge's midpoint), so that another repair can follow.
AngleRepairStats repair_small_angles(Mesh& mesh, const ScaleSpaceEdgeDetector& detector,
                                     std::vector<Vec3>& ed_start, const AngleRepairParams& params);

}  // namespace refine
