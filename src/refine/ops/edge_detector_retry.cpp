// ED's second chance for the vertices the crossing guard held back (edge_detector.h).
#include <cmath>

#include "refine/core/parallel.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// Each round places most of the vertices that can be placed at all (a held-back neighbour
// placed in one round makes room for the next); three rounds bound the cost.
constexpr int kRetryRounds = 3;

}  // namespace

// From a rough mesh, search lines that converge (strongly curved tips, a vertex far outside
// a convex part) can swap neighbouring vertices on the edge: every vertex finds the edge, yet
// their triangles fold over and the guard holds them back, some by millimetres. Their
// neighbours' new places lie on the edge in the right order, so a search from the centroid of
// the one-ring finds an edge point that keeps it; a vertex held back by another sheet (two
// sheets closer than D) finds that sheet again, and the guard holds it back again.
int ScaleSpaceEdgeDetector::retry_held_back(Mesh& mesh, const std::vector<Vec3>& start,
                                            const std::vector<Vec3>& bright,
                                            std::vector<EdgeLocation>& found,
                                            std::vector<Vec3>& target,
                                            std::vector<char>& held) const {
  const std::size_t n = mesh.n_vertices();
  const double capture = params_.max_distance_mm;
  int released = 0;
  for (int round = 0; round < kRetryRounds; ++round) {
    std::vector<int> retry;
    // A thin wall's vertex keeps its fitted edge: a plain search would find a biased one.
    for (std::size_t v = 0; v < n; ++v)
      if (held[v] && found[v].status != EdgeStatus::ThinWall) retry.push_back(static_cast<int>(v));
    if (retry.empty()) break;
    for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
    std::vector<EdgeLocation> again(retry.size());
    parallel_for(retry.size(), params_.threads, [&](std::size_t i) {
      const VertexHandle v(retry[i]);
      Vec3 centroid{};
      int ring = 0;
      for (const VertexHandle w : mesh.vv_range(v)) centroid += mesh.position(w.idx()), ++ring;
      again[i].status = EdgeStatus::NotDetected;
      if (ring == 0) return;
      EdgeLocation e = locate(centroid / ring, capture, bright[retry[i]]);
      if (!on_an_edge(e.status)) return;
      const double moved = norm(e.position - start[retry[i]]);
      if (moved > capture) return;  // beyond this ED's region of capture: stays held back
      again[i] = e;
    });
    std::vector<Vec3> proposed = target;
    for (std::size_t i = 0; i < retry.size(); ++i)
      if (again[i].status != EdgeStatus::NotDetected) proposed[retry[i]] = again[i].position;
    std::vector<char> held_again;
    hold_back_crossing_moves(mesh, proposed, params_.threads, &held_again);
    int placed = 0;
    for (std::size_t i = 0; i < retry.size(); ++i) {
      const int v = retry[i];
      if (again[i].status == EdgeStatus::NotDetected || held_again[v]) continue;
      found[v] = again[i];
      held[v] = 0;
      ++placed;
    }
    target = proposed;
    released += placed;
    if (placed == 0) break;
  }
  for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
  return released;
}

}  // namespace refine
