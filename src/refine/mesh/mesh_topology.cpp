// The topology measures on the half-edge mesh, the soup's figures from its own edges (no copy
// to a soup, no sort of its edges).
#include <numeric>

#include "refine/mesh/mesh.h"
#include "refine/mesh/topology.h"

namespace refine {

std::vector<int> vertex_components(const Mesh& mesh, int* count) {
  // Joined along the edges, not the triangles: the same components, without the soup's copy.
  const int n = static_cast<int>(mesh.n_vertices());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const EdgeHandle e : mesh.edges()) {
    const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
    if (mesh.is_boundary(h) && mesh.is_boundary(mesh.opposite_halfedge_handle(h))) continue;
    parent[root(mesh.from_vertex_handle(h).idx())] = root(mesh.to_vertex_handle(h).idx());
  }
  std::vector<int> id(n, -1), component(n);
  int next = 0;
  for (int v = 0; v < n; ++v) {
    const int r = root(v);
    if (id[r] < 0) id[r] = next++;
    component[v] = id[r];
  }
  if (count) *count = next;
  return component;
}

TopologySummary summarize_topology(const Mesh& mesh) {
  // The soup's edges, as its edge_list() would sort them out: an edge with no triangle left
  // is not one of them.
  std::vector<EdgeRecord> edges;
  edges.reserve(mesh.n_edges());
  for (const EdgeHandle e : mesh.edges()) {
    const HalfedgeHandle h = mesh.halfedge_handle(e, 0);
    const int faces = !mesh.is_boundary(h) + !mesh.is_boundary(mesh.opposite_halfedge_handle(h));
    if (faces == 0) continue;
    const int a = mesh.from_vertex_handle(h).idx(), b = mesh.to_vertex_handle(h).idx();
    edges.push_back({std::min(a, b), std::max(a, b), faces});
  }
  return summarize_topology(static_cast<int>(mesh.n_vertices()), edges, mesh.triangles());
}

}  // namespace refine
