#include "refine/mesh/untangle.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {

UntangleStats untangle(Mesh& mesh, double max_move_mm, int threads,
                       std::vector<std::pair<int, int>> pairs) {
  constexpr int kMaxSteps = 40, kStallSteps = 3;
  UntangleStats s;
  const std::vector<Vec3> start = mesh.positions();
  s.before = static_cast<int>(pairs.size());
  int best = s.before, stalled = 0;
  std::vector<Vec3> best_positions = start;
  const std::vector<Triangle> triangles = mesh.triangles();
  while (!pairs.empty() && s.steps < kMaxSteps && stalled < kStallSteps) {
    ++s.steps;
    std::vector<char> crossing(mesh.n_vertices(), 0);
    for (const auto& [f, g] : pairs)
      for (int c : triangles[f]) crossing[c] = 1;
    for (const auto& [f, g] : pairs)
      for (int c : triangles[g]) crossing[c] = 1;
    std::vector<Vec3> target = mesh.positions();
    for (const VertexHandle v : mesh.vertices()) {
      if (!crossing[v.idx()] || mesh.is_boundary(v)) continue;
      Vec3 mean;
      int n = 0;
      for (const VertexHandle w : mesh.vv_range(v)) mean += mesh.point(w), ++n;
      if (!n) continue;
      Vec3 to = mean / static_cast<double>(n);
      const Vec3 off = to - start[v.idx()];
      const double d = norm(off);
      if (d > max_move_mm) to = start[v.idx()] + off * (max_move_mm / d);
      target[v.idx()] = to;
    }
    hold_back_crossing_moves(mesh, target, threads);
    std::vector<char> moved(mesh.n_vertices(), 0);
    for (std::size_t v = 0; v < target.size(); ++v) {
      moved[v] = target[v] != mesh.position(v);
      mesh.set_position(v, target[v]);
    }
    // Pairs of triangles that kept their corners cross as they did: only the moved ones are
    // tested again (a whole-mesh count took 0.2-0.4 s a step at 414k triangles).
    std::vector<int> moved_triangles;
    std::vector<char> is_moved(triangles.size(), 0);
    for (std::size_t f = 0; f < triangles.size(); ++f)
      if (moved[triangles[f][0]] || moved[triangles[f][1]] || moved[triangles[f][2]]) {
        moved_triangles.push_back(static_cast<int>(f));
        is_moved[f] = 1;
      }
    std::vector<std::pair<int, int>> kept;
    for (const auto& p : pairs)
      if (!is_moved[p.first] && !is_moved[p.second]) kept.push_back(p);
    pairs = crossing_pairs_involving(mesh.to_soup(), moved_triangles);
    pairs.insert(pairs.end(), kept.begin(), kept.end());
    std::sort(pairs.begin(), pairs.end());
    const int now = static_cast<int>(pairs.size());
    if (now < best) {
      best = now;
      best_positions = mesh.positions();
      stalled = 0;
    } else {
      ++stalled;
    }
  }
  for (std::size_t v = 0; v < best_positions.size(); ++v) {
    if (best_positions[v] != start[v]) ++s.moved_vertices;
    mesh.set_position(v, best_positions[v]);
  }
  s.after = best;
  return s;
}

}  // namespace refine
