// The loops of a mesh's boundary edges, which hole filling closes (hole_filling.h).
#include <algorithm>
#include <cstdint>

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
  BoundaryEdges out;
  for (std::size_t a = 0; a < n; ++a)
    for (int k = start[a]; k < start[a + 1]; ++k) {
      const int b = to[k];
      bool back = false;
      for (int j = start[b]; j < start[b + 1] && !back; ++j) back = to[j] == static_cast<int>(a);
      if (back) continue;
      out.next[static_cast<int>(a)] = b;
      out.third[static_cast<int>(a)] = corner[k];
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
