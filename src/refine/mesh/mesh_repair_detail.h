#pragma once
// What repair_mesh's orientation pass (mesh_orientation.cpp) and the rest of the repair
// (mesh_repair.cpp) share; not an interface for other modules.
#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "refine/mesh/mesh_repair.h"

namespace refine::repair_detail {

inline std::uint64_t edge_key(int a, int b) {
  return (std::uint64_t{static_cast<std::uint32_t>(std::min(a, b))} << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// Triangles on each undirected edge, as one sorted array (a hash map of vectors costs ten
// times as much on a 400k-triangle mesh).
class EdgeFaces {
 public:
  explicit EdgeFaces(const TriangleSoup& m) {
    entries_.reserve(3 * m.triangles.size());
    for (std::size_t f = 0; f < m.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        entries_.push_back(
            {edge_key(m.triangles[f][c], m.triangles[f][(c + 1) % 3]), static_cast<int>(f)});
    std::sort(entries_.begin(), entries_.end());
  }
  // The triangles on edge (a, b), in increasing order: how many, and the first two.
  struct On {
    int count = 0, first = -1, second = -1;
  };
  On on(int a, int b) const {
    const std::uint64_t key = edge_key(a, b);
    auto it =
        std::lower_bound(entries_.begin(), entries_.end(), std::pair<std::uint64_t, int>{key, -1});
    On out;
    for (; it != entries_.end() && it->first == key; ++it) {
      if (out.count == 0) out.first = it->second;
      if (out.count == 1) out.second = it->second;
      ++out.count;
    }
    return out;
  }

 private:
  std::vector<std::pair<std::uint64_t, int>> entries_;
};

// Orients every component like its first triangle (breadth first across edges of two
// triangles). Returns the component of each triangle; `closed` receives, per component,
// whether it has no boundary. Throws InvalidInput naming `source` for a Moebius strip.
std::vector<int> orient(TriangleSoup& m, RepairStats& stats, const std::string& source,
                        std::vector<char>& closed_component);

// Closed components face away from the object: outward (positive volume) when they lie
// inside an even number of others, inward when odd (the wall of a cavity, the inner surface
// of a shell), which is the orientation of the solid they bound.
void orient_closed_components(TriangleSoup& m, const std::vector<std::vector<int>>& closed,
                              RepairStats& stats);

}  // namespace refine::repair_detail
