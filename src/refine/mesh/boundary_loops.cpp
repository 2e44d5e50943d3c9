// The loops of a mesh's boundary edges, which hole filling closes (hole_filling.h).
#include <algorithm>
#include <cstdint>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/hole_patch.h"
#include "refine/mesh/topology.h"

namespace refine {
namespace hole_detail {

BoundaryEdges boundary_edges(const TriangleSoup& m) {
  std::unordered_map<std::uint64_t, int> corner;
  corner.reserve(3 * m.triangles.size());
  for (const Triangle& t : m.triangles)
    for (int c = 0; c < 3; ++c) corner[directed_key(t[c], t[(c + 1) % 3])] = t[(c + 2) % 3];
  BoundaryEdges out;
  for (const auto& [key, c] : corner) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    if (corner.count(directed_key(b, a))) continue;
    out.next[a] = b;
    out.third[a] = c;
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
