#pragma once
// Read-only connectivity facts of an indexed triangle mesh.
#include <cstdint>
#include <vector>

#include "refine/mesh/mesh.h"

namespace refine {

// Undirected edge (a < b) with the faces on it.
struct EdgeRecord {
  int a, b;
  int face_count;
};

// All undirected edges, sorted by (a, b): deterministic order for every caller.
std::vector<EdgeRecord> edge_list(const Mesh& mesh);

// Neighbours of every vertex, in increasing index order.
std::vector<std::vector<int>> vertex_neighbours(const Mesh& mesh);

// Triangles around every vertex.
std::vector<std::vector<int>> vertex_triangles(const Mesh& mesh);

struct TopologySummary {
  int vertices = 0, edges = 0, triangles = 0;
  int boundary_edges = 0;
  int components = 0;
  int euler_characteristic = 0;
  int genus = 0;  // sum over closed components of (2 - chi_c) / 2
  bool closed() const { return boundary_edges == 0; }
};

TopologySummary summarize_topology(const Mesh& mesh);

}  // namespace refine
