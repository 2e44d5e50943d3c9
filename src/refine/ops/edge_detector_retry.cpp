// ED's second chance for the vertices the crossing guard held back (edge_detector.h).
#include <algorithm>
#include <cmath>
#include <memory>

#include "refine/core/parallel.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// Each round places most of the vertices that can be placed at all (a held-back neighbour
// placed in one round makes room for the next); three rounds bound the cost (the first alone,
// the two after it with the neighbours giving way).
constexpr int kRetryRounds = 3;
// The guard passes a round that lets neighbours give way may take to drop the groups it holds
// (each pass judges every triangle; one or two are the rule).
constexpr int kMaxGroupPasses = 4;
// A new edge point this close to the refused one (a tenth of the final scale: well below an
// edge, above the search's own spread) is that point found again.
constexpr double kSamePointSigmas = 0.1;

}  // namespace

// From a rough mesh, search lines that converge (strongly curved tips, a vertex far outside
// a convex part) can swap neighbouring vertices on the edge: every vertex finds the edge, yet
// their triangles fold over and the guard holds them back, some by millimetres. Their
// neighbours' new places lie on the edge in the right order, so a search from the centroid of
// the one-ring finds an edge point that keeps it; a vertex held back by another sheet (two
// sheets closer than D) finds that sheet again, and the guard holds it back again. Where the
// neighbours' places themselves leave no room (a fold whose vertices all lie on the edge, out
// of order), they give way: each searches again from its own ring's centroid, which moves it
// along the edge, and the vertex with the neighbours that gave way for it move together or
// not at all.
void ScaleSpaceEdgeDetector::retry_held_back(
    EdgeDetectorStats& stats, Mesh& mesh, const std::vector<Vec3>& start,
    const std::vector<Vec3>& bright, const std::vector<double>& wall_thickness,
    std::vector<EdgeLocation>& found, std::vector<Vec3>& target, std::vector<char>& held) const {
  const std::size_t n = mesh.n_vertices();
  const double capture = params_.max_distance_mm;
  stats.released = stats.gave_way = 0;
  std::vector<char> moved(n, 1);     // in the previous round (every vertex before the first)
  std::vector<char> gave_way(n, 0);  // counted once per vertex, whatever the rounds
  const std::vector<Triangle> triangles = mesh.triangles();
  for (int round = 0; round < kRetryRounds; ++round) {
    for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
    std::vector<int> retry;
    for (std::size_t v = 0; v < n; ++v) {
      // A vertex placed by a wall fit keeps it: a plain search would find a pushed-apart
      // maximum (its thickness is finite also where the fit was clamped at D).
      if (!held[v] || std::isfinite(wall_thickness[v])) continue;
      // After the first round only a vertex whose ring moved can find another centroid; the
      // second, the first whose neighbours give way, takes every vertex still held.
      bool ring_moved = round <= 1;
      for (const VertexHandle w : mesh.vv_range(VertexHandle(static_cast<int>(v))))
        ring_moved = ring_moved || moved[w.idx()];
      if (ring_moved) retry.push_back(static_cast<int>(v));
    }
    if (retry.empty()) break;
    // From the second round on, the placed neighbours of a vertex still held back give way:
    // they search again from their own ring's centroid, which moves them along the edge (a
    // fold between vertices that all lie on the edge is undone by tangential moves alone).
    std::vector<int> give_way;
    std::vector<int> owner(n, -1);  // the held vertex a giving-way neighbour moves for
    if (round > 0)
      for (const int v : retry)
        for (const VertexHandle w : mesh.vv_range(VertexHandle(v)))
          if (!held[w.idx()] && owner[w.idx()] < 0 && on_an_edge(found[w.idx()].status) &&
              !std::isfinite(wall_thickness[w.idx()])) {
            owner[w.idx()] = v;
            give_way.push_back(w.idx());
          }
    std::vector<int> searched = retry;
    searched.insert(searched.end(), give_way.begin(), give_way.end());
    std::vector<EdgeLocation> again(searched.size());
    parallel_for(searched.size(), params_.threads, [&](std::size_t i) {
      const int v = searched[i];
      const bool giving_way = i >= retry.size();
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
      // Beyond this ED's region of capture from where the vertex started, a held-back vertex
      // goes D towards that edge point, as the first search's vertices do (an ellipsoid's
      // tips from a mesh 4.5 mm short of them with D = 4: the search from the centroid found
      // the tip 4.02-4.12 mm away, and the vertex stayed 3 mm short); a vertex on its edge
      // that gives way stays there.
      const Vec3 reach = e.position - start[v];
      const double reach_mm = norm(reach);
      if (reach_mm > capture) {
        if (giving_way) return;
        e.position = start[v] + reach * (capture / reach_mm);
        e.status = EdgeStatus::CaptureLimit;
      }
      // In the first round, the edge point the guard refused already (a second sheet found
      // again) leaves the vertex where it is, rather than creeping closer by the guard's
      // partial moves round after round; later, with neighbours giving way, that point may fit,
      // and the round keeps it only if it does.
      if (round == 0 && norm(e.position - found[v].position) < kSamePointSigmas * final_sigma_)
        return;
      again[i] = e;
    });
    auto propose = [&](const std::vector<char>& dropped) {
      std::vector<Vec3> proposed = target;
      for (std::size_t i = 0; i < searched.size(); ++i)
        if (again[i].status != EdgeStatus::NotDetected && !dropped[i])
          proposed[searched[i]] = again[i].position;
      return proposed;
    };
    std::vector<char> dropped(searched.size(), 0);
    std::vector<char> held_again;
    std::vector<Vec3> allowed = propose(dropped);
    hold_back_crossing_moves(triangles, target, allowed, params_.threads, &held_again);
    if (round > 0) {
      // A vertex and the neighbours that give way for it move together, or not at all: a group
      // with a member the guard holds back is dropped whole, and the guard judges the rest
      // again, until no member of a group left is held (dropping only grows, and with every
      // group dropped nothing moves). So from the second round no vertex moves part of the
      // way: none creeps, and no neighbour leaves its edge.
      auto group_of = [&](std::size_t i) {
        return i < retry.size() ? searched[i] : owner[searched[i]];
      };
      std::vector<char> group_fails(n, 0);
      for (std::size_t i = 0; i < retry.size(); ++i)
        if (again[i].status == EdgeStatus::NotDetected) group_fails[retry[i]] = 1;
      for (int pass = 0;; ++pass) {
        for (std::size_t i = 0; i < searched.size(); ++i)
          if (!dropped[i] && held_again[searched[i]]) group_fails[group_of(i)] = 1;
        bool dropped_more = false;
        for (std::size_t i = 0; i < searched.size(); ++i)
          if (!dropped[i] && group_fails[group_of(i)]) dropped[i] = 1, dropped_more = true;
        if (!dropped_more) break;
        // Each pass judges every triangle again: past a few, the round moves nothing.
        if (pass + 1 >= kMaxGroupPasses) {
          std::fill(dropped.begin(), dropped.end(), 1);
          allowed = target;
          std::fill(held_again.begin(), held_again.end(), 0);
          break;
        }
        allowed = propose(dropped);
        hold_back_crossing_moves(triangles, target, allowed, params_.threads, &held_again);
      }
    }
    int placed = 0;
    for (std::size_t i = 0; i < searched.size(); ++i) {
      const int v = searched[i];
      // In the first round a vertex the guard holds again stays held where it let it go.
      if (again[i].status == EdgeStatus::NotDetected || dropped[i] || held_again[v]) continue;
      found[v] = again[i];
      placed += held[v];
      if (!held[v]) gave_way[v] = 1;
      held[v] = 0;
    }
    for (std::size_t v = 0; v < n; ++v) moved[v] = allowed[v] != target[v];
    target = allowed;
    stats.released += placed;
    if (placed == 0 && round > 0) break;
  }
  for (std::size_t v = 0; v < n; ++v) mesh.set_position(v, target[v]);
  for (const char g : gave_way) stats.gave_way += g;
}

}  // namespace refine
