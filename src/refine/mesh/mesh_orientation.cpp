// repair_mesh's orientation pass: each component made consistent, then each closed one turned
// to face away from the solid it bounds.
#include <memory>

#include "refine/core/errors.h"
#include "refine/mesh/mesh_repair_detail.h"
#include "refine/mesh/winding_index.h"

namespace refine::repair_detail {

void orient_closed_components(TriangleSoup& m, const std::vector<std::vector<int>>& closed,
                              RepairStats& stats) {
  const std::size_t n = closed.size();
  std::vector<double> volume6(n, 0);
  std::vector<Vec3> lo(n), hi(n);
  for (std::size_t c = 0; c < n; ++c) {
    lo[c] = hi[c] = m.positions[m.triangles[closed[c][0]][0]];
    for (int f : closed[c]) {
      const Triangle& t = m.triangles[f];
      volume6[c] += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]]));
      for (int v : t)
        for (int a = 0; a < 3; ++a)
          lo[c][a] = std::min(lo[c][a], m.positions[v][a]),
          hi[c][a] = std::max(hi[c][a], m.positions[v][a]);
    }
  }
  // Outward first (the winding numbers below need it), then the depth of every component.
  std::vector<char> was_outward(n);
  for (std::size_t c = 0; c < n; ++c) {
    was_outward[c] = volume6[c] > 0;
    if (!was_outward[c]) {
      for (int f : closed[c]) std::swap(m.triangles[f][1], m.triangles[f][2]);
      volume6[c] = -volume6[c];
    }
  }
  // Inside another when most of five corners spread over it are (components that cross
  // each other are not nested, whatever one corner says).
  constexpr std::size_t kSamples = 5;
  std::vector<int> depth(n, 0);
  std::vector<std::unique_ptr<WindingIndex>> index(n);  // made for the components tested
  for (std::size_t c = 0; c < n; ++c) {
    for (std::size_t d = 0; d < n; ++d) {
      if (d == c || volume6[d] <= volume6[c]) continue;
      std::size_t inside = 0;
      for (std::size_t k = 0; k < kSamples; ++k) {
        const Vec3 p = m.positions[m.triangles[closed[c][k * closed[c].size() / kSamples]][0]];
        bool in_box = true;
        for (int a = 0; a < 3; ++a) in_box = in_box && p[a] >= lo[d][a] && p[a] <= hi[d][a];
        if (!in_box) continue;
        if (!index[d]) index[d] = std::make_unique<WindingIndex>(m, closed[d]);
        inside += index[d]->winding_number(p) > 0;
      }
      depth[c] += inside * 2 > kSamples;
    }
  }
  for (std::size_t c = 0; c < n; ++c) {
    const bool outward = depth[c] % 2 == 0;
    if (!outward)
      for (int f : closed[c]) std::swap(m.triangles[f][1], m.triangles[f][2]);
    stats.reversed_components += outward != static_cast<bool>(was_outward[c]);
  }
}

std::vector<int> orient(TriangleSoup& m, RepairStats& stats, const std::string& source,
                        std::vector<char>& closed_component) {
  const EdgeFaces faces(m);
  const std::size_t nt = m.triangles.size();
  std::vector<int> component(nt, -1);
  int components = 0;
  auto has_directed = [&](int f, int a, int b) {
    const Triangle& t = m.triangles[f];
    for (int c = 0; c < 3; ++c)
      if (t[c] == a && t[(c + 1) % 3] == b) return true;
    return false;
  };
  for (std::size_t seed = 0; seed < nt; ++seed) {
    if (component[seed] >= 0) continue;
    const int id = components++;
    std::vector<int> queue{static_cast<int>(seed)};
    component[seed] = id;
    bool closed = true;
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const int f = queue[q];
      for (int c = 0; c < 3; ++c) {
        const int a = m.triangles[f][c], b = m.triangles[f][(c + 1) % 3];
        const auto on = faces.on(a, b);
        if (on.count != 2) {
          closed = false;
          continue;
        }
        const int g = on.first == f ? on.second : on.first;
        const bool agrees = has_directed(g, b, a);
        if (component[g] < 0) {
          component[g] = id;
          if (!agrees) {
            std::swap(m.triangles[g][1], m.triangles[g][2]);
            ++stats.flipped_triangles;
          }
          queue.push_back(g);
        } else if (!agrees) {
          throw InvalidInput(source +
                             ": a component is not orientable (a Moebius strip) at edge (" +
                             std::to_string(a) + ", " + std::to_string(b) + ")");
        }
      }
    }
    closed_component.push_back(closed);
  }
  return component;
}

}  // namespace refine::repair_detail
