#include "refine/mesh/topology.h"

#include <algorithm>
#include <numeric>

namespace refine {
namespace {

// Sorts items whose key() holds a vertex number in its high 32 bits: one counting pass over
// those (at most `vertices` of them), then each vertex's few items by `<`. The same order as
// std::sort, in linear time: the topology summaries sort three keys per triangle each time
// (1.2M keys for the 512^3 bench mesh, ~80 ms a sort).
template <typename T, typename Key>
void sort_by_vertex(std::vector<T>& items, std::size_t vertices, Key key) {
  if (items.size() < 2) return;
  std::size_t high = 0;
  for (const T& x : items) high = std::max<std::size_t>(high, key(x) >> 32);
  if (high >= std::max<std::size_t>(vertices, items.size())) {  // not a vertex number: no buckets
    std::sort(items.begin(), items.end());
    return;
  }
  std::vector<std::size_t> start(high + 2, 0);
  for (const T& x : items) ++start[(key(x) >> 32) + 1];
  for (std::size_t v = 1; v < start.size(); ++v) start[v] += start[v - 1];
  std::vector<T> sorted(items.size());
  std::vector<std::size_t> next(start.begin(), start.end() - 1);
  for (const T& x : items) sorted[next[key(x) >> 32]++] = x;
  for (std::size_t v = 0; v + 1 < start.size(); ++v)
    if (start[v + 1] - start[v] > 1)
      std::sort(sorted.begin() + start[v], sorted.begin() + start[v + 1]);
  items.swap(sorted);
}

}  // namespace

std::vector<EdgeRecord> edge_list(const TriangleSoup& mesh) {
  std::vector<std::uint64_t> keys;
  keys.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) {
      const auto a = static_cast<std::uint32_t>(std::min(t[c], t[(c + 1) % 3]));
      const auto b = static_cast<std::uint32_t>(std::max(t[c], t[(c + 1) % 3]));
      keys.push_back((std::uint64_t{a} << 32) | b);
    }
  sort_by_vertex(keys, mesh.positions.size(), [](std::uint64_t k) { return k; });
  std::vector<EdgeRecord> edges;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    edges.push_back({static_cast<int>(keys[i] >> 32), static_cast<int>(keys[i] & 0xffffffffu),
                     static_cast<int>(j - i)});
    i = j;
  }
  return edges;
}

VertexTriangles::VertexTriangles(const std::vector<Triangle>& triangles, std::size_t vertices)
    : first(vertices + 1, 0) {
  for (const Triangle& t : triangles)
    for (int c : t) ++first[c + 1];
  for (std::size_t v = 0; v < vertices; ++v) first[v + 1] += first[v];
  around.resize(first[vertices]);
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int c : triangles[f]) around[fill[c]++] = static_cast<int>(f);
}

std::vector<char> boundary_vertices(const std::vector<Triangle>& triangles,
                                    const VertexTriangles& of_vertex) {
  const std::size_t n = of_vertex.first.size() - 1;
  std::vector<char> boundary(n, 0);
  std::vector<int> out, in;
  for (std::size_t v = 0; v < n; ++v) {
    out.clear();
    in.clear();
    for (int i = of_vertex.first[v]; i < of_vertex.first[v + 1]; ++i) {
      const Triangle& t = triangles[of_vertex.around[i]];
      const int c = corner_of(t, static_cast<int>(v));
      out.push_back(t[(c + 1) % 3]);
      in.push_back(t[(c + 2) % 3]);
    }
    std::sort(out.begin(), out.end());
    std::sort(in.begin(), in.end());
    boundary[v] = out != in;
  }
  return boundary;
}

std::vector<std::vector<int>> vertex_neighbours(const TriangleSoup& mesh) {
  std::vector<std::vector<int>> nb(mesh.positions.size());
  for (const auto& e : edge_list(mesh)) {
    nb[e.a].push_back(e.b);
    nb[e.b].push_back(e.a);
  }
  for (auto& n : nb) std::sort(n.begin(), n.end());
  return nb;
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

std::vector<int> triangle_union_find(const TriangleSoup& mesh) {
  std::vector<int> parent(mesh.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.triangles) {
    parent[find_root(parent, t[0])] = find_root(parent, t[1]);
    parent[find_root(parent, t[1])] = find_root(parent, t[2]);
  }
  return parent;
}

namespace {

// The roots of a union-find over the vertices numbered 0.. in order of their smallest vertex.
std::vector<int> number_components(std::vector<int>& parent, int* count) {
  const int n = static_cast<int>(parent.size());
  std::vector<int> id(n, -1), component(n);
  int next = 0;
  for (int v = 0; v < n; ++v) {
    const int r = find_root(parent, v);
    if (id[r] < 0) id[r] = next++;
    component[v] = id[r];
  }
  if (count) *count = next;
  return component;
}

}  // namespace

std::vector<int> vertex_components(const TriangleSoup& mesh, int* count) {
  std::vector<int> parent = triangle_union_find(mesh);
  return number_components(parent, count);
}

std::vector<int> vertex_components(int vertices, const std::vector<EdgeRecord>& edges, int* count) {
  std::vector<int> parent(vertices);
  std::iota(parent.begin(), parent.end(), 0);
  for (const EdgeRecord& e : edges) parent[find_root(parent, e.a)] = find_root(parent, e.b);
  return number_components(parent, count);
}

TopologySummary summarize_topology(int vertices, const std::vector<EdgeRecord>& edges,
                                   const std::vector<Triangle>& triangles) {
  TopologySummary s;
  const int n = vertices;
  s.vertices = n;
  s.edges = static_cast<int>(edges.size());
  s.triangles = static_cast<int>(triangles.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& e : edges) {
    if (e.face_count == 1) ++s.boundary_edges;
    parent[find_root(parent, e.a)] = find_root(parent, e.b);
  }
  // The boundary loops: the independent cycles of the graph of boundary edges, per component
  // its edges - vertices + pieces (on a manifold mesh each boundary vertex has two edges and
  // each piece is one loop; two loops pinched at a vertex are one piece but two cycles).
  std::vector<int> loop_parent(n);
  std::iota(loop_parent.begin(), loop_parent.end(), 0);
  std::vector<char> on_boundary(n, 0);
  for (const auto& e : edges)
    if (e.face_count == 1) {
      loop_parent[find_root(loop_parent, e.a)] = find_root(loop_parent, e.b);
      on_boundary[e.a] = on_boundary[e.b] = 1;
    }
  std::vector<int> comp_v(n, 0), comp_e(n, 0), comp_f(n, 0), comp_loops(n, 0);
  for (int v = 0; v < n; ++v) {
    const int c = find_root(parent, v);
    ++comp_v[c];
    if (!on_boundary[v]) continue;
    --comp_loops[c];                                      // a vertex of the boundary graph
    if (find_root(loop_parent, v) == v) ++comp_loops[c];  // a piece of it
  }
  for (const auto& e : edges) {
    const int c = find_root(parent, e.a);
    ++comp_e[c];
    if (e.face_count == 1) ++comp_loops[c];  // an edge of it
  }
  for (const auto& t : triangles) ++comp_f[find_root(parent, t[0])];
  for (int v = 0; v < n; ++v) {
    if (find_root(parent, v) != v || comp_f[v] == 0) continue;
    ++s.components;
    s.boundary_loops += comp_loops[v];
    const int chi = comp_v[v] - comp_e[v] + comp_f[v];
    s.euler_characteristic += chi;
    // chi = 2 - 2 g - b for a surface with b boundary loops.
    s.genus += (2 - chi - comp_loops[v]) / 2;
  }
  return s;
}

TopologySummary summarize_topology(const TriangleSoup& mesh) {
  return summarize_topology(static_cast<int>(mesh.positions.size()), edge_list(mesh),
                            mesh.triangles);
}

}  // namespace refine
