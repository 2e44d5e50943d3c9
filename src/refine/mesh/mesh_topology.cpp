// The topology measures on the half-edge mesh, the soup's figures from its own edges (no copy
// to a soup, no sort of its edges).
#include <algorithm>

#include "refine/mesh/mesh.h"
#include "refine/mesh/topology.h"

namespace refine {

namespace {

// The soup's edges, as its edge_list() would sort them out: an edge with no triangle left is
// not one of them.
std::vector<EdgeRecord> edges_with_triangles(const Mesh& mesh) {
  std::vector<EdgeRecord> edges;
  edges.reserve(mesh.n_edges());
  for (const EdgeHandle e : mesh.edges()) {
    const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
    const int faces = !mesh.is_boundary(h) + !mesh.is_boundary(mesh.opposite_halfedge_handle(h));
    if (faces == 0) continue;
    const int a = mesh.from_vertex_handle(h).idx(), b = mesh.to_vertex_handle(h).idx();
    edges.push_back({std::min(a, b), std::max(a, b), faces});
  }
  return edges;
}

}  // namespace

std::vector<int> vertex_components(const Mesh& mesh, int* count) {
  // Joined along the edges, not the triangles: the same components, without the soup's copy.
  return vertex_components(static_cast<int>(mesh.n_vertices()), edges_with_triangles(mesh), count);
}

TopologySummary summarize_topology(const Mesh& mesh) {
  return summarize_topology(static_cast<int>(mesh.n_vertices()), edges_with_triangles(mesh),
                            mesh.triangles());
}

}  // namespace refine
