#include "refine/mesh/crossing_guard.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include "refine/core/parallel.h"
#include "refine/mesh/crossing_broad_phase.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_box.h"
#include "refine/mesh/triangle_intersection.h"

namespace refine {
namespace {

// A move is taken whole, then halved three times, then dropped: five states per vertex, four
// changes at most, so the rounds end (a round changes at least one vertex).
constexpr int kHalvings = 3;

// A triangle's box in floats rounded outward: a prefilter that never drops a pair whose double
// boxes meet (triangles_cross decides; it may see a few more pairs a float step apart), at
// half the memory.
struct FloatBox {
  std::array<float, 3> lo, hi;
};

bool overlaps(const FloatBox& a, const FloatBox& b) {
  return a.lo[0] <= b.hi[0] && b.lo[0] <= a.hi[0] && a.lo[1] <= b.hi[1] && b.lo[1] <= a.hi[1] &&
         a.lo[2] <= b.hi[2] && b.lo[2] <= a.hi[2];
}

FloatBox float_box_of(const std::vector<Vec3>& p, const Triangle& t) {
  const Box b = box_of(p, t);
  FloatBox f;
  for (int a = 0; a < 3; ++a) {
    f.lo[a] = std::nextafter(static_cast<float>(b.lo[a]), -std::numeric_limits<float>::infinity());
    f.hi[a] = std::nextafter(static_cast<float>(b.hi[a]), std::numeric_limits<float>::infinity());
  }
  return f;
}

// Every triangle's box, in an array each thread keeps between calls: at 5M triangles it is
// 124 MB, which a fresh allocation faulted in again at every guard call (mmap'd, being over
// glibc's largest heap threshold), while making the boxes where they are tested cost a tenth
// more smoothing time on the 512^3 bench's remesh row. A nested call finds the array taken
// and makes its own. The largest array stays until the thread ends (the main thread's: the
// run), 24 bytes a triangle.
class TriangleBoxes {
 public:
  TriangleBoxes(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles,
                int threads)
      : boxes_(std::move(kept())) {
    boxes_.resize(triangles.size());
    parallel_for(triangles.size(), threads,
                 [&](std::size_t f) { boxes_[f] = float_box_of(positions, triangles[f]); });
  }
  ~TriangleBoxes() {
    if (kept().capacity() < boxes_.capacity()) kept() = std::move(boxes_);
  }
  TriangleBoxes(const TriangleBoxes&) = delete;
  TriangleBoxes& operator=(const TriangleBoxes&) = delete;
  const std::vector<FloatBox>& all() const { return boxes_; }
  void update(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles, int f) {
    boxes_[f] = float_box_of(positions, triangles[f]);
  }

 private:
  static std::vector<FloatBox>& kept() {
    thread_local std::vector<FloatBox> boxes;
    return boxes;
  }
  std::vector<FloatBox> boxes_;
};

// The pairs (f, g), f < g, with one of them in `subset`, of triangles at `positions` whose
// surfaces share a cell (surface_grid.h) and that `test(f, g)` accepts: the subset in a grid,
// every triangle a query, so that a subset of a few triangles costs a few grid cells and one
// box test per triangle outside the subset's box. `boxes`: every triangle's at `positions`.
template <class Test>
std::vector<std::pair<int, int>> pairs_involving(const std::vector<Vec3>& positions,
                                                 const std::vector<Triangle>& triangles,
                                                 const std::vector<FloatBox>& boxes,
                                                 const std::vector<int>& hub,
                                                 const std::vector<int>& subset, int threads,
                                                 const Test& test) {
  if (subset.empty()) return {};
  const std::size_t nt = triangles.size();
  std::vector<char> in_subset(nt, 0);
  std::vector<Triangle> corners;
  for (const int f : subset) {
    in_subset[f] = 1;
    corners.push_back(triangles[f]);
  }
  const CrossingBroadPhase grid({positions, triangles, subset, hub},
                                grid_cell_size(positions, corners), threads);
  // A query outside the subset's box would be clamped into the grid's border cells and test
  // their entries in vain: passed over at once.
  FloatBox reach = boxes[subset[0]];
  for (const int f : subset) {
    const FloatBox& b = boxes[f];
    for (int a = 0; a < 3; ++a)
      reach.lo[a] = std::min(reach.lo[a], b.lo[a]), reach.hi[a] = std::max(reach.hi[a], b.hi[a]);
  }
  // The pairs per block of queries (not per triangle: a round of the guard over a handful of
  // triangles would allocate a list for each of the mesh's).
  constexpr std::size_t kBlock = 4096;
  std::vector<std::vector<std::pair<int, int>>> hits((nt + kBlock - 1) / kBlock);
  parallel_for(hits.size(), threads, [&](std::size_t block) {
    for (std::size_t g = block * kBlock; g < std::min(nt, (block + 1) * kBlock); ++g) {
      const FloatBox& box = boxes[g];
      if (!overlaps(box, reach)) continue;
      const Triangle& t = triangles[g];
      grid.candidates(points_at(positions, t), t, hub[g], [&](int f) {
        // A pair within the subset is met from both ends: kept from its lower end.
        if (f == static_cast<int>(g) || (in_subset[g] && f < static_cast<int>(g))) return;
        if (overlaps(box, boxes[f]) && test(f, static_cast<int>(g)))
          hits[block].push_back(
              {std::min(f, static_cast<int>(g)), std::max(f, static_cast<int>(g))});
      });
    }
  });
  std::vector<std::pair<int, int>> out;
  for (const auto& h : hits) out.insert(out.end(), h.begin(), h.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

std::vector<std::pair<int, int>> crossing_pairs_involving(const TriangleSoup& mesh,
                                                          const std::vector<int>& subset) {
  if (subset.empty()) return {};
  const std::vector<int> hub = hub_of_triangles(mesh.triangles, mesh.positions.size());
  const TriangleBoxes boxes(mesh.positions, mesh.triangles, 0);
  return pairs_involving(
      mesh.positions, mesh.triangles, boxes.all(), hub, subset, 0, [&](int f, int g) {
        return triangles_cross(mesh.positions, mesh.triangles[f], mesh.triangles[g]);
      });
}

std::vector<std::pair<int, int>> crossing_pairs(const TriangleSoup& mesh) {
  std::vector<int> every(mesh.triangles.size());
  for (std::size_t f = 0; f < every.size(); ++f) every[f] = static_cast<int>(f);
  return crossing_pairs_involving(mesh, every);
}

int count_self_intersections(const TriangleSoup& mesh) {
  return static_cast<int>(crossing_pairs(mesh).size());
}

int count_self_intersections(const Mesh& mesh) {
  return count_self_intersections(mesh.to_soup());
}

CrossingGuardStats hold_back_crossing_moves(const Mesh& mesh, std::vector<Vec3>& target,
                                            int threads, std::vector<char>* held) {
  // The rounds visit every triangle's corners many times: plain arrays, taken once.
  return hold_back_crossing_moves(mesh.triangles(), mesh.positions(), target, threads, held);
}

CrossingGuardStats hold_back_crossing_moves(const std::vector<Triangle>& triangles,
                                            const std::vector<Vec3>& from,
                                            std::vector<Vec3>& target, int threads,
                                            std::vector<char>* held) {
  CrossingGuardStats stats;
  const std::size_t nv = from.size(), nt = triangles.size();
  if (held) held->assign(nv, 0);
  std::vector<char> moving_vertex(nv, 0);
  bool any = false;
  for (std::size_t v = 0; v < nv; ++v) any |= (moving_vertex[v] = target[v] != from[v]);
  if (!any || nt == 0) return stats;
  const std::vector<Vec3> proposed = target;
  std::vector<char> moving(nt, 0);
  for (std::size_t f = 0; f < nt; ++f) {
    const Triangle& t = triangles[f];
    moving[f] = moving_vertex[t[0]] || moving_vertex[t[1]] || moving_vertex[t[2]];
  }
  const std::vector<int> hub = hub_of_triangles(triangles, nv);
  std::vector<int> level(nv, 0);  // halvings so far; kHalvings + 1 = stays
  std::vector<int> check;         // triangles to test this round
  for (std::size_t f = 0; f < nt; ++f)
    if (moving[f]) check.push_back(static_cast<int>(f));
  std::unique_ptr<VertexTriangles> of_vertex;  // made at the first hold
  TriangleBoxes boxes(target, triangles, threads);
  // Each round tests the triangles to check against every triangle, all where they are now:
  // the first round every moving triangle, the later ones the few around held-back vertices
  // (in a grid of their own, which a triangle outside their box passes over at once).
  while (!check.empty()) {
    ++stats.rounds;
    const auto pairs =
        pairs_involving(target, triangles, boxes.all(), hub, check, threads, [&](int f, int g) {
          const Triangle &s = triangles[f], &t = triangles[g];
          return triangles_cross(target, s, t) && !triangles_cross(from, s, t);
        });
    if (pairs.empty()) break;
    std::vector<char> step_back(nv, 0);
    for (const auto& [f, g] : pairs) {
      for (int c : triangles[f]) step_back[c] = 1;
      for (int c : triangles[g]) step_back[c] = 1;
    }
    // Every vertex of a crossing pair that still moves goes back by half its move (or all
    // of it); the triangles around the vertices that changed are tested again.
    std::vector<char> retest(nt, 0);
    if (!of_vertex) of_vertex = std::make_unique<VertexTriangles>(triangles, nv);
    bool changed = false;
    for (std::size_t v = 0; v < nv; ++v) {
      if (!step_back[v] || !moving_vertex[v] || level[v] > kHalvings) continue;
      ++level[v];
      const double keep = level[v] > kHalvings ? 0.0 : 1.0 / static_cast<double>(1 << level[v]);
      target[v] = from[v] + (proposed[v] - from[v]) * keep;
      changed = true;
      for (int i = of_vertex->first[v]; i < of_vertex->first[v + 1]; ++i)
        retest[of_vertex->around[i]] = 1;
    }
    // A pair whose every moving corner is back at its start crosses as it did before: the
    // loop cannot end with a new crossing, and it ends, since each vertex changes at most
    // kHalvings + 1 times.
    if (!changed) break;
    check.clear();
    for (std::size_t f = 0; f < nt; ++f)
      if (retest[f]) {
        check.push_back(static_cast<int>(f));
        boxes.update(target, triangles, static_cast<int>(f));
      }
  }
  for (std::size_t v = 0; v < nv; ++v)
    if (level[v] > 0) {
      ++stats.held_back;
      if (held) (*held)[v] = 1;
    }
  return stats;
}

}  // namespace refine
