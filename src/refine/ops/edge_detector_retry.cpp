// ED's second chance for the vertices the crossing guard held back (edge_detector.h).
#include <cmath>
#include <memory>

#include "refine/core/parallel.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// Each round places most of the vertices that can be placed at all (a held-back neighbour
// placed in one round makes room for the next); three rounds bound the cost.
constexpr int kRetryRounds = 3;
// A new edge point this close to the refused one (a tenth of the final scale: well below an
// edge, above the search's own spread) is that point found again.
constexpr double kSamePointSigmas = 0.1;

}  // namespace

// From a rough mesh, search lines that converge (strongly curved tips, a vertex far outside
// a convex part) can swap neighbouring vertices on the edge: every vertex finds the edge, yet
// their triangles fold over and the guard holds them back, some by millimetres. Their
// neighbours' new places lie on the edge in the right order, so a search from the centroid of
// the one-ring finds an edge point that keeps it; a vertex held back by another sheet (two
// sheets closer than D) finds that sheet again, and the guard holds it back again.
int ScaleSpaceEdgeDetector::retry_held_back(Mesh& mesh, const std::vector<Vec3>& start,
                                            const std::vector<Vec3>& bright,
                                            const std::vector<double>& wall_thickness,
                                            std::vector<EdgeLocation>& found,
                                            std::vector<Vec3>& target,
                                            std::vector<char>& held) const {
  const std::size_t n = mesh.n_vertices();
  const double capture = params_.max_distance_mm;
  int released = 0;
  std::vector<char> moved(n, 1);  // in the previous round (every vertex before the first)
  const std::vector<Triangle> triangles = mesh.triangles();
  for (int round = 0; round < kRetryRounds; ++round) {
    for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
    std::vector<int> retry;
    for (std::size_t v = 0; v < n; ++v) {
      // A vertex placed by a wall fit keeps it: a plain search would find a pushed-apart
      // maximum (its thickness is finite also where the fit was clamped at D).
      if (!held[v] || std::isfinite(wall_thickness[v])) continue;
      // After the first round only a vertex whose ring moved can find another centroid.
      bool ring_moved = round == 0;
      for (const VertexHandle w : mesh.vv_range(VertexHandle(static_cast<int>(v))))
        ring_moved = ring_moved || moved[w.idx()];
      if (ring_moved) retry.push_back(static_cast<int>(v));
    }
    if (retry.empty()) break;
    std::vector<EdgeLocation> again(retry.size());
    parallel_for(retry.size(), params_.threads, [&](std::size_t i) {
      const int v = retry[i];
      Vec3 centroid{};
      int ring = 0;
      for (const VertexHandle w : mesh.vv_range(VertexHandle(v)))
        centroid += mesh.position(w.idx()), ++ring;
      again[i].status = EdgeStatus::NotDetected;
      if (ring == 0) return;
      std::shared_ptr<const WallProfile> wall;
      EdgeLocation e = locate(centroid / ring, capture, bright[v], &wall);
      // On a thin wall the plain maximum is pushed apart: the next ED fits the wall instead.
      if (!on_an_edge(e.status) || wall) return;
      // Beyond this ED's region of capture, or the edge point the guard refused already (a
      // second sheet found again): the vertex stays where it is, rather than creeping closer
      // by the guard's partial moves round after round.
      if (norm(e.position - start[v]) > capture ||
          norm(e.position - found[v].position) < kSamePointSigmas * final_sigma_)
        return;
      again[i] = e;
    });
    std::vector<Vec3> proposed = target;
    for (std::size_t i = 0; i < retry.size(); ++i)
      if (again[i].status != EdgeStatus::NotDetected) proposed[retry[i]] = again[i].position;
    std::vector<char> held_again;
    hold_back_crossing_moves(triangles, target, proposed, params_.threads, &held_again);
    int placed = 0;
    for (std::size_t i = 0; i < retry.size(); ++i) {
      const int v = retry[i];
      if (again[i].status == EdgeStatus::NotDetected || held_again[v]) continue;
      found[v] = again[i];
      held[v] = 0;
      ++placed;
    }
    for (std::size_t v = 0; v < n; ++v) {
      const Vec3& a = proposed[v];
      const Vec3& b = target[v];
      moved[v] = a != b;
    }
    target = proposed;
    released += placed;
    if (placed == 0) break;
  }
  for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
  return released;
}

}  // namespace refine
