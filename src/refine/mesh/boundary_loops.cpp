// The loops of a mesh's boundary edges, which hole filling closes (hole_filling.h).
#include <algorithm>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/hole_patch.h"
#include "refine/mesh/topology.h"

namespace refine {
namespace hole_detail {

BoundaryEdges boundary_edges(const TriangleSoup& m) {
  // Each vertex's outgoing directed edges, in triangle order: an edge is on the boundary where
  // its far end has none back (a hash of every edge cost a fifth of a Slicer brain surface's
  // excision tries).
  const std::size_t n = m.positions.size();
  std::vector<int> start(n + 1, 0);
  for (const Triangle& t : m.triangles)
    for (const int c : t) ++start[c + 1];
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<int> to(start[n]), corner(start[n]);
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (const Triangle& t : m.triangles)
      for (int c = 0; c < 3; ++c) {
        const int k = fill[t[c]]++;
        to[k] = t[(c + 1) % 3];
        corner[k] = t[(c + 2) % 3];
      }
  }
  // Each list sorted by its far end (ties in triangle order), searched for the edge back: a fan
  // pole of valence 100,000 costs a search per edge, not a scan of its list.
  std::vector<int> order(start[n]);
  for (std::size_t v = 0; v < n; ++v) {
    auto* first = order.data() + start[v];
    auto* last = order.data() + start[v + 1];
    for (int k = start[v]; k < start[v + 1]; ++k) order[k] = k;
    std::stable_sort(first, last, [&](int x, int y) { return to[x] < to[y]; });
  }
  std::vector<int> sorted_to(start[n]), sorted_corner(start[n]);
  for (int k = 0; k < start[n]; ++k)
    sorted_to[k] = to[order[k]], sorted_corner[k] = corner[order[k]];
  BoundaryEdges out;
  // Where a vertex has two boundary edges out (a non-manifold vertex), the one to the
  // higher-numbered vertex is kept (the hash this replaced kept either).
  for (std::size_t a = 0; a < n; ++a)
    for (int k = start[a]; k < start[a + 1]; ++k) {
      const int b = sorted_to[k];
      if (std::binary_search(sorted_to.begin() + start[b], sorted_to.begin() + start[b + 1],
                             static_cast<int>(a)))
        continue;
      out.next[static_cast<int>(a)] = b;
      out.third[static_cast<int>(a)] = sorted_corner[k];
    }
  return out;
}

std::vector<std::vector<int>> loops_of(const BoundaryEdges& b) {
  std::vector<int> starts;
  for (const auto& [a, next] : b.next) starts.push_back(a);
  std::sort(starts.begin(), starts.end());  // loops in a fixed order
  std::unordered_map<int, char> seen;
  std::vector<std::vector<int>> loops;
  for (int s : starts) {
    if (seen[s]) continue;
    std::vector<int> loop;
    for (int v = s; !seen[v]; v = b.next.at(v)) {
      seen[v] = 1;
      loop.push_back(v);
      if (!b.next.count(b.next.at(v))) break;  // not closed: cannot be, on a manifold
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace hole_detail

std::vector<std::vector<int>> boundary_loops(const TriangleSoup& mesh) {
  return hole_detail::loops_of(hole_detail::boundary_edges(mesh));
}

}  // namespace refine
