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

// A directed edge from -> to as one key, ordered by from, then to.
inline std::uint64_t directed_key(int from, int to) {
  return (std::uint64_t{static_cast<std::uint32_t>(from)} << 32) | static_cast<std::uint32_t>(to);
}

// Each vertex's triangles in one array, in increasing order (a vector per vertex was an
// allocation each, and a sort of every edge key the checks' main cost on 5M triangles).
struct VertexTriangles {
  VertexTriangles(const std::vector<Triangle>& triangles, std::size_t vertices);
  std::vector<int> first;  // vertex v's triangles: around[first[v]] .. around[first[v + 1] - 1]
  std::vector<int> around;
};

// Which corner of `t` (0, 1 or 2) vertex v is; v must be one of them.
inline int corner_of(const Triangle& t, int v) {
  return t[0] == v ? 0 : t[1] == v ? 1 : 2;
}

// Whether each vertex is on a boundary edge, given that no directed edge repeats (a vertex
// whose triangles' edges out of it are not the reverses of those into it).
std::vector<char> boundary_vertices(const std::vector<Triangle>& triangles,
                                    const VertexTriangles& of_vertex);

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
// The union-find behind it: each vertex's parent, joined over every triangle's corners, and
// the root of x (halving the path to it).
std::vector<int> triangle_union_find(const TriangleSoup& mesh);
int find_root(std::vector<int>& parent, int x);
std::vector<int> vertex_components(const Mesh& mesh, int* count = nullptr);
// The same joined along `edges` (each once; an edge with no triangle is not one of them).
std::vector<int> vertex_components(int vertices, const std::vector<EdgeRecord>& edges,
                                   int* count = nullptr);

}  // namespace refine
