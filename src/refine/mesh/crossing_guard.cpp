#include "refine/mesh/crossing_guard.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_intersection.h"

namespace refine {
namespace {

// A move is taken whole, then halved three times, then dropped: five states per vertex, four
// changes at most, so the rounds end (a round changes at least one vertex).
constexpr int kHalvings = 3;

struct Box {
  Vec3 lo, hi;
};

bool overlaps(const Box& a, const Box& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
         a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}

Box box_of(const std::vector<Vec3>& p, const Triangle& t) {
  Box b{p[t[0]], p[t[0]]};
  for (int c : t)
    for (int a = 0; a < 3; ++a)
      b.lo[a] = std::min(b.lo[a], p[c][a]), b.hi[a] = std::max(b.hi[a], p[c][a]);
  return b;
}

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

namespace refine {

// A dense grid of linked lists in one array: no allocation per cell (a hash map of vectors
// cost 36 s for the first coarsening pass of a 1.9M-vertex iso-surface).
struct TriangleIndex::Cells {
  using Range = std::array<long long, 6>;  // cells i0, i1, j0, j1, k0, k1 (inclusive)
  static constexpr Range kNoCells = {1, 0, 1, 0, 1, 0};
  double size = 1;
  Vec3 lo;
  long long dim[3] = {1, 1, 1};
  std::vector<int> head;                     // per cell: its newest entry, or -1
  std::vector<std::pair<int, int>> entries;  // (face, next entry of the same cell)
  // Per face, the cell range it was last registered in: a face that changes is added only to
  // the cells it did not hold already (ES and RM change the same faces over and over). The
  // entries it leaves behind are stale: a query skips them by this range, and once they
  // outnumber the live ones the lists are rebuilt (coarsening a 1.2M-vertex iso-surface
  // replaces faces ~6M times; the stale entries had made its crossing checks 40 % of the run).
  std::vector<Range> range;
  // Per face, its box when last registered: the callers replace or skip every face whose
  // corners move, so it is current for every face a query tests, and one load instead of
  // three corners scattered over the positions.
  std::vector<Box> box;
  long long live = 0;  // sum of the faces' range sizes
  // Per face, the last query that tested it: a face in several of a query's cells is tested
  // once. Queries are serial (the index is not for concurrent use).
  std::vector<unsigned> seen;
  unsigned query = 0;

  static long long cells_in(const Range& r) {
    return std::max(0LL, r[1] - r[0] + 1) * std::max(0LL, r[3] - r[2] + 1) *
           std::max(0LL, r[5] - r[4] + 1);
  }
  static bool holds(const Range& r, long long i, long long j, long long k) {
    return i >= r[0] && i <= r[1] && j >= r[2] && j <= r[3] && k >= r[4] && k <= r[5];
  }
  long long axis_cell(double x, int a) const {
    return std::clamp(static_cast<long long>((x - lo[a]) / size), 0LL, dim[a] - 1);
  }
  Range range_of(const Box& b) const {
    return {axis_cell(b.lo.x, 0), axis_cell(b.hi.x, 0), axis_cell(b.lo.y, 1),
            axis_cell(b.hi.y, 1), axis_cell(b.lo.z, 2), axis_cell(b.hi.z, 2)};
  }
  std::size_t cell_index(long long i, long long j, long long k) const {
    return static_cast<std::size_t>((k * dim[1] + j) * dim[0] + i);
  }
  void register_face(int face, const Box& b) {
    const Range r = range_of(b);
    if (face >= static_cast<int>(range.size())) {
      range.resize(face + 1, kNoCells);
      seen.resize(face + 1, 0);
      box.resize(face + 1);
    }
    box[face] = b;
    const Range& old = range[face];
    for (long long k = r[4]; k <= r[5]; ++k)
      for (long long j = r[2]; j <= r[3]; ++j)
        for (long long i = r[0]; i <= r[1]; ++i)
          if (!holds(old, i, j, k)) add(cell_index(i, j, k), face);
    live += cells_in(r) - cells_in(old);
    range[face] = r;
    if (static_cast<long long>(entries.size()) > 2 * live + 4096) rebuild();
  }
  void unregister_face(int face) {
    live -= cells_in(range[face]);
    range[face] = kNoCells;
  }
  void add(std::size_t cell, int face) {
    entries.push_back({face, head[cell]});
    head[cell] = static_cast<int>(entries.size() - 1);
  }
  // The lists again from the ranges, without stale or repeated entries.
  void rebuild() {
    std::fill(head.begin(), head.end(), -1);
    entries.clear();
    for (std::size_t f = 0; f < range.size(); ++f) {
      const Range& r = range[f];
      for (long long k = r[4]; k <= r[5]; ++k)
        for (long long j = r[2]; j <= r[3]; ++j)
          for (long long i = r[0]; i <= r[1]; ++i) add(cell_index(i, j, k), static_cast<int>(f));
    }
  }
  unsigned next_query() {
    if (++query == 0) {  // wrapped: forget every mark
      std::fill(seen.begin(), seen.end(), 0);
      query = 1;
    }
    return query;
  }
  // fn(face) once for every face registered in a cell of `b`, skipping stale entries.
  template <class Fn>
  void for_faces(const Box& b, Fn&& fn) {
    // Clamped to the grid (never wrapped): a point outside it belongs to the border cell.
    const Range r = range_of(b);
    const unsigned q = next_query();
    for (long long k = r[4]; k <= r[5]; ++k)
      for (long long j = r[2]; j <= r[3]; ++j)
        for (long long i = r[0]; i <= r[1]; ++i)
          for (int e = head[cell_index(i, j, k)]; e >= 0; e = entries[e].second) {
            const int g = entries[e].first;
            if (seen[g] == q || !holds(range[g], i, j, k)) continue;
            seen[g] = q;
            if (fn(g)) return;
          }
  }
};

TriangleIndex::TriangleIndex(std::vector<Vec3> positions, std::vector<Triangle> triangles)
    : positions_(std::move(positions)),
      triangles_(std::move(triangles)),
      removed_(triangles_.size(), 0),
      cells_(new Cells) {
  double edge_sum = 0;
  cells_->lo = positions_.empty() ? Vec3{} : positions_[0];
  Vec3 hi = cells_->lo;
  for (const Vec3& p : positions_)
    for (int a = 0; a < 3; ++a)
      cells_->lo[a] = std::min(cells_->lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  for (const Triangle& t : triangles_) edge_sum += norm(positions_[t[1]] - positions_[t[0]]);
  cells_->size = std::max(
      2 * edge_sum / static_cast<double>(std::max<std::size_t>(1, triangles_.size())), 1e-9);
  // At most about 8 cells per triangle over the mesh's box, so that one huge triangle (or a
  // far vertex) cannot make a triangle touch billions of cells.
  const double cells_wanted = 4.0 * static_cast<double>(triangles_.size()) + 64;
  auto cells_along = [&](int a) { return std::floor((hi[a] - cells_->lo[a]) / cells_->size) + 1; };
  while (!(cells_along(0) * cells_along(1) * cells_along(2) <= cells_wanted &&
           std::max({cells_along(0), cells_along(1), cells_along(2)}) < (1 << 21)))
    cells_->size *= 1.5;
  for (int a = 0; a < 3; ++a) cells_->dim[a] = static_cast<long long>(cells_along(a));
  cells_->head.assign(static_cast<std::size_t>(cells_->dim[0] * cells_->dim[1] * cells_->dim[2]),
                      -1);
  cells_->entries.reserve(4 * triangles_.size());
  cells_->range.assign(triangles_.size(), Cells::kNoCells);
  cells_->seen.assign(triangles_.size(), 0);
  cells_->box.resize(triangles_.size());
  for (std::size_t f = 0; f < triangles_.size(); ++f)
    cells_->register_face(static_cast<int>(f), box_of(positions_, triangles_[f]));
}

TriangleIndex::~TriangleIndex() {
  delete cells_;
}

bool TriangleIndex::crosses_any(const std::vector<Triangle>& ts,
                                const std::vector<int>& skip) const {
  if (ts.empty()) return false;
  // The new triangles among themselves: a collapse's or a move's ring can fold through
  // itself, and its old faces are in `skip`.
  for (std::size_t i = 0; i < ts.size(); ++i)
    for (std::size_t j = i + 1; j < ts.size(); ++j)
      if (triangles_cross(positions_, ts[i], ts[j])) return true;
  std::vector<Box> boxes;
  Box all = box_of(positions_, ts[0]);
  for (const Triangle& t : ts) {
    boxes.push_back(box_of(positions_, t));
    for (int a = 0; a < 3; ++a)
      all.lo[a] = std::min(all.lo[a], boxes.back().lo[a]),
      all.hi[a] = std::max(all.hi[a], boxes.back().hi[a]);
  }
  bool hit = false;
  cells_->for_faces(all, [&](int g) {
    if (removed_[g]) return false;
    if (std::find(skip.begin(), skip.end(), g) != skip.end()) return false;
    const Box& other_box = cells_->box[g];
    if (!overlaps(all, other_box)) return false;
    const Triangle& other = triangles_[g];
    for (std::size_t i = 0; i < ts.size() && !hit; ++i)
      hit = overlaps(boxes[i], other_box) && triangles_cross(positions_, ts[i], other);
    return hit;
  });
  return hit;
}

bool TriangleIndex::crosses_any(const Triangle& t, const std::vector<int>& skip) const {
  const Box box = box_of(positions_, t);
  bool hit = false;
  cells_->for_faces(box, [&](int g) {
    if (removed_[g] || std::find(skip.begin(), skip.end(), g) != skip.end()) return false;
    hit = overlaps(box, cells_->box[g]) && triangles_cross(positions_, t, triangles_[g]);
    return hit;
  });
  return hit;
}

void TriangleIndex::remove(int face) {
  removed_[face] = 1;
  cells_->unregister_face(face);
}

void TriangleIndex::replace(int face, const Triangle& t) {
  if (face >= static_cast<int>(triangles_.size())) {
    triangles_.resize(face + 1, t);
    removed_.resize(face + 1, 0);
  }
  triangles_[face] = t;
  removed_[face] = 0;
  // Stale entries of the old corners stay: they only cost a box test.
  cells_->register_face(face, box_of(positions_, t));
}

}  // namespace refine
