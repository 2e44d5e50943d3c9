#pragma once
// The half-edge connectivity that OpenMesh's add_face() builds from triangles added one by one,
// built on plain arrays, to the same handle: the same edges in the same order, the same next,
// previous and face of every halfedge, and the same outgoing halfedge of every vertex (where
// one-ring circulation starts, and so the order of every sum over a one-ring). add_face finds
// each triangle's edges by walking its start corner's outgoing halfedges, which made reading a
// vertex of valence N cost N^2 / 2 steps (2.2 s at a fan pole of valence 32,000); here they
// come from a table of the soup's edges made in one sort. Its walks to relink fans (where
// triangles around a vertex arrive out of order) and to find a vertex's boundary halfedge are
// add_face's own. Mesh::assign_soup uses it where a vertex has 256 triangles or more; below,
// add_face itself is faster.
#include <cstddef>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

struct HalfEdgeArrays {
  // Per halfedge: halfedges 2e and 2e + 1 are edge e's, 2e from the corner that made the edge
  // to the next one. -1: none (a boundary halfedge has no face).
  std::vector<int> to_vertex, next, prev, face;
  std::vector<int> vertex_halfedge;  // per vertex, -1 for an unused vertex
  std::vector<int> face_halfedge;    // per triangle
  std::size_t edges() const { return to_vertex.size() / 2; }
};

// Adds the first `count` of `triangles` in order as add_face() would; their corners must be
// vertex numbers below `vertices`. Returns -1, or the first triangle that add_face() would
// refuse (a complex vertex or edge, or a fan it cannot relink) or that repeats a corner
// (which add_face asserts against), and then `out` holds the triangles before it.
int build_half_edges(std::size_t vertices, const std::vector<Triangle>& triangles,
                     std::size_t count, HalfEdgeArrays& out);

}  // namespace refine
