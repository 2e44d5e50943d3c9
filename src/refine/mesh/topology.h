#pragma once
// Read-only connectivity facts of an indexed triangle mesh.
#include <cstdint>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

class Mesh;

// Undirected edge (a < b) with the faces on it.
struct EdgeRecord {
  int a, b;
  int face_count;
};

// All undirected edges, sorted by (a, b): deterministic order for every caller.
std::vector<EdgeRecord> edge_list(const TriangleSoup& mesh);

// Every triangle's directed edges t[c] -> t[c+1] as (from << 32 | to, triangle), sorted by
// key then triangle: a repeated key is an orientation conflict or a non-manifold edge, and
// the triangle across an edge is found by binary search for the reversed key.
struct DirectedEdge {
  std::uint64_t key;
  int triangle;
  bool operator<(const DirectedEdge& o) const {
    return key != o.key ? key < o.key : triangle < o.triangle;
  }
};
inline std::uint64_t directed_key(int from, int to) {
  return (std::uint64_t{static_cast<std::uint32_t>(from)} << 32) | static_cast<std::uint32_t>(to);
}
std::vector<DirectedEdge> directed_edges(const TriangleSoup& mesh);
// The triangle on the other side of from -> to (the one holding to -> from), or -1.
int triangle_across(const std::vector<DirectedEdge>& edges, int from, int to);

// Neighbours of every vertex, in increasing index order.
std::vector<std::vector<int>> vertex_neighbours(const TriangleSoup& mesh);

struct TopologySummary {
  int vertices = 0, edges = 0, triangles = 0;
  int boundary_edges = 0;
  int boundary_loops = 0;  // the independent cycles of the graph of boundary edges
  int components = 0;
  int euler_characteristic = 0;
  // The sum over components of (2 - chi_c - b_c) / 2, b_c its boundary loops: the handles of
  // open components count too (a non-manifold soup's figure is a count, not a genus).
  int genus = 0;
  bool closed() const { return boundary_edges == 0; }
};

TopologySummary summarize_topology(const TriangleSoup& mesh);
// The same from the mesh's edges, each once (a half-edge mesh has them without a sort).
TopologySummary summarize_topology(int vertices, const std::vector<EdgeRecord>& edges,
                                   const std::vector<Triangle>& triangles);
TopologySummary summarize_topology(const Mesh& mesh);

// The connected component of every vertex, numbered 0.. in order of their smallest vertex;
// `count` receives how many there are.
std::vector<int> vertex_components(const TriangleSoup& mesh, int* count = nullptr);
std::vector<int> vertex_components(const Mesh& mesh, int* count = nullptr);

}  // namespace refine
