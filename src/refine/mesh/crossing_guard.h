#pragma once
// Keeps vertex moves from making a mesh cross itself. ED, every smoother and remeshing
// propose new positions; where a proposed move would make two triangles cross that do not
// cross now, the vertices of both go part of the way (the move halved, then a quarter, an
// eighth) or stay, until no new crossing is left. Crossings the mesh already had are allowed
// to remain (an input that crosses itself is never made worse, and never blocks a step).
// The end state is what is checked: a piece of surface moved through another in one step
// without cutting it on the way out would pass. ED's moves are bounded by D and smoothing's
// by a fraction of an edge, so a sheet would have to be thinner than that all around.
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

class Mesh;

struct CrossingGuardStats {
  int held_back = 0;  // vertices that moved less than proposed (or not at all)
  int rounds = 0;     // checking rounds, the first included
};

// `target`: the proposed position of every vertex (mesh.positions are the current ones);
// on return, the positions to take instead. `threads` as in parallel_for; the result does
// not depend on it. `held`, if given, receives 1 for every held-back vertex.
CrossingGuardStats hold_back_crossing_moves(const Mesh& mesh, std::vector<Vec3>& target,
                                            int threads, std::vector<char>* held = nullptr);
// The same on the mesh's triangles with its vertices at `from`: for callers that check one
// mesh's moves again and again (the triangle list of 5M triangles takes a while to make).
CrossingGuardStats hold_back_crossing_moves(const std::vector<Triangle>& triangles,
                                            const std::vector<Vec3>& from,
                                            std::vector<Vec3>& target, int threads,
                                            std::vector<char>* held = nullptr);

}  // namespace refine
