#include "refine/mesh/triangle_index.h"

#include <algorithm>
#include <cstdint>
#include <unordered_map>

#include "refine/mesh/cell_raster.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/triangle_box.h"
#include "refine/mesh/triangle_intersection.h"

namespace refine {

// Linked lists in one array: no allocation per cell (a hash map of vectors cost 36 s for the
// first coarsening pass of a 1.9M-vertex iso-surface). A face that changes is registered
// anew under a new version; the entries of its old versions are stale, passed over by a
// query, and once they outnumber the live ones the lists are made again (coarsening a
// 1.2M-vertex iso-surface replaces faces ~6M times). A group's entries in a cell are a list
// of their own (a bucket), which the cell's list points to.
struct TriangleIndex::Cells {
  struct Entry {
    int face;  // < 0: the bucket -1 - face
    unsigned version;
    int next;
  };
  struct Bucket {
    int group, head;
  };
  CellRaster raster;
  std::vector<int> head;  // per cell: its newest entry, or -1
  std::vector<Entry> entries;
  std::vector<Bucket> buckets;
  // (cell, group) -> bucket: the groups' surfaces, and their edges opposite the hub.
  std::unordered_map<std::uint64_t, int> surface_buckets, edge_buckets;
  // Per face.
  std::vector<unsigned> version;
  std::vector<int> group;        // its hub, or -1
  std::vector<int> entry_count;  // its entries at its version
  std::vector<char> live;        // registered, not removed
  // Its box when registered: the callers replace or skip every face whose corners move, so it
  // is current for every face a query tests, and one load instead of three scattered corners.
  std::vector<Box> box;
  // The last query that tested it: a face in several of a query's cells is tested once.
  std::vector<unsigned> seen;
  unsigned query = 0;
  // Per vertex: live faces around it, and in its group.
  std::vector<int> valence, group_size;
  long long live_entries = 0;

  static std::uint64_t key(std::size_t cell, int group) {
    return (static_cast<std::uint64_t>(cell) << 32) | static_cast<std::uint32_t>(group);
  }
  void grow_faces(std::size_t n) {
    if (n <= live.size()) return;
    version.resize(n, 0);
    group.resize(n, -1);
    entry_count.resize(n, 0);
    live.resize(n, 0);
    box.resize(n);
    seen.resize(n, 0);
  }
  void grow_vertices(std::size_t n) {
    if (n <= valence.size()) return;
    valence.resize(n, 0);
    group_size.resize(n, 0);
  }
  void push(int& list, int face, unsigned v) {
    entries.push_back({face, v, list});
    list = static_cast<int>(entries.size() - 1);
  }
  int& bucket_list(std::unordered_map<std::uint64_t, int>& buckets_of, std::size_t cell, int g,
                   bool pointed_to) {
    const auto [it, made] = buckets_of.try_emplace(key(cell, g), static_cast<int>(buckets.size()));
    if (made) {
      buckets.push_back({g, -1});
      if (pointed_to) push(head[cell], -1 - it->second, 0);
    }
    return buckets[it->second].head;
  }
  // The cells of `t`, each once.
  template <class Fn>
  void for_each_cell(const TrianglePoints& t, Fn&& fn) const {
    thread_local std::vector<std::size_t> cells;
    cells.clear();
    if (raster.for_cells(t, [&](std::size_t c) { cells.push_back(c); })) {
      for (std::size_t c : cells) fn(c);
      return;
    }
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    for (std::size_t c : cells) fn(c);
  }

  // Enters face f (its corners counted in the valences already) under a new version.
  void enter(int f, const std::vector<Vec3>& positions, const Triangle& t) {
    const TrianglePoints points = points_at(positions, t);
    const unsigned v = ++version[f];
    const int g = group[f] = refine::hub_of(t, valence);
    int count = 0;
    for_each_cell(points, [&](std::size_t c) {
      push(g < 0 ? head[c] : bucket_list(surface_buckets, c, g, true), f, v);
      ++count;
    });
    if (g >= 0) {
      ++group_size[g];
      for_each_cell(opposite_edge(points, t, g), [&](std::size_t c) {
        push(bucket_list(edge_buckets, c, g, false), f, v);
        ++count;
      });
    }
    box[f] = box_of(positions, t);
    live[f] = 1;
    entry_count[f] = count;
    live_entries += count;
  }
  // Takes face f out (its corners still counted).
  void leave(int f) {
    if (!live[f]) return;
    live[f] = 0;
    ++version[f];
    if (group[f] >= 0) --group_size[group[f]];
    live_entries -= entry_count[f];
  }
  // The lists again, of the live faces only.
  void rebuild(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles) {
    std::fill(head.begin(), head.end(), -1);
    entries.clear();
    buckets.clear();
    surface_buckets.clear();
    edge_buckets.clear();
    std::fill(group_size.begin(), group_size.end(), 0);
    live_entries = 0;
    for (std::size_t f = 0; f < live.size(); ++f)
      if (live[f]) enter(static_cast<int>(f), positions, triangles[f]);
  }
  void rebuild_if_stale(const std::vector<Vec3>& positions,
                        const std::vector<Triangle>& triangles) {
    if (static_cast<long long>(entries.size()) > 2 * live_entries + 4096)
      rebuild(positions, triangles);
  }
  unsigned next_query() {
    if (++query == 0) {  // wrapped: forget every mark
      std::fill(seen.begin(), seen.end(), 0);
      query = 1;
    }
    return query;
  }

  // Does one of ts[0 .. n) cross a live face not in `skip`? One walk over their cells (a
  // collapse's ring of triangles shares most of them), each face met tested against each.
  bool crosses(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles,
               const Triangle* ts, std::size_t n, const std::vector<int>& skip) {
    thread_local std::vector<Box> boxes;
    thread_local std::vector<std::size_t> all_cells;
    boxes.clear();
    all_cells.clear();
    for (std::size_t i = 0; i < n; ++i) {
      boxes.push_back(box_of(positions, ts[i]));
      for_each_cell(points_at(positions, ts[i]), [&](std::size_t c) { all_cells.push_back(c); });
    }
    if (n > 1) {
      std::sort(all_cells.begin(), all_cells.end());
      all_cells.erase(std::unique(all_cells.begin(), all_cells.end()), all_cells.end());
    }
    bool hit = false;
    unsigned q = next_query();
    // g against those of ts whose boxes it meets; `only`: just that one.
    auto test = [&](int g, std::size_t only) {
      if (seen[g] == q) return;
      seen[g] = q;
      if (!live[g] || std::find(skip.begin(), skip.end(), g) != skip.end()) return;
      const std::size_t from = only < n ? only : 0, to = only < n ? only + 1 : n;
      for (std::size_t i = from; i < to && !hit; ++i)
        hit = overlaps(boxes[i], box[g]) && triangles_cross(positions, ts[i], triangles[g]);
    };
    auto scan = [&](int e, std::size_t only) {
      for (; e >= 0 && !hit; e = entries[e].next)
        if (entries[e].version == version[entries[e].face]) test(entries[e].face, only);
    };
    // A group's faces share its hub with those of ts that have it as a corner: passed over
    // where all of ts do, and found below.
    auto corner_of_all = [&](int v) {
      for (std::size_t i = 0; i < n; ++i)
        if (v != ts[i][0] && v != ts[i][1] && v != ts[i][2]) return false;
      return true;
    };
    for (const std::size_t c : all_cells) {
      for (int e = head[c]; e >= 0 && !hit; e = entries[e].next) {
        const Entry& entry = entries[e];
        if (entry.face < 0) {
          const Bucket& b = buckets[-1 - entry.face];
          if (!corner_of_all(b.group)) scan(b.head, n);
        } else if (entry.version == version[entry.face]) {
          test(entry.face, n);
        }
      }
      if (hit) return true;
    }
    // Those: where t's edge opposite the corner meets their surfaces, or theirs meets t.
    for (std::size_t i = 0; i < n && !hit; ++i) {
      const Triangle& t = ts[i];
      const TrianglePoints points = points_at(positions, t);
      for (int k = 0; k < 3 && !hit; ++k) {
        const int g = t[k];
        if ((k > 0 && g == t[0]) || (k > 1 && g == t[1])) continue;
        if (g >= static_cast<int>(group_size.size()) || group_size[g] == 0) continue;
        q = next_query();
        for_each_cell(opposite_edge(points, t, g), [&](std::size_t c) {
          const auto it = surface_buckets.find(key(c, g));
          if (!hit && it != surface_buckets.end()) scan(buckets[it->second].head, i);
        });
        for_each_cell(points, [&](std::size_t c) {
          const auto it = edge_buckets.find(key(c, g));
          if (!hit && it != edge_buckets.end()) scan(buckets[it->second].head, i);
        });
      }
    }
    return hit;
  }
};

TriangleIndex::TriangleIndex(std::vector<Vec3> positions, std::vector<Triangle> triangles)
    : positions_(std::move(positions)), triangles_(std::move(triangles)), cells_(new Cells) {
  Vec3 lo = positions_.empty() ? Vec3{} : positions_[0], hi = lo;
  for (const Vec3& p : positions_)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  // About two edge lengths for a mesh of even triangles, finer for needles (by their area, as
  // the static grids; by their edges, a fan pole's cells were as wide as its needles were long,
  // and each held all of them).
  const double size = 2 * grid_cell_size(positions_, triangles_);
  // At most about 4 cells per triangle over the mesh's box, so that one huge triangle (or a
  // far vertex) cannot make a triangle touch billions of cells.
  cells_->raster = CellRaster(lo, hi, size, 4.0 * static_cast<double>(triangles_.size()) + 64);
  cells_->head.assign(cells_->raster.cells(), -1);
  cells_->entries.reserve(4 * triangles_.size());
  cells_->grow_faces(triangles_.size());
  cells_->grow_vertices(positions_.size());
  for (const Triangle& t : triangles_)
    for (int c : t) ++cells_->valence[c];
  for (std::size_t f = 0; f < triangles_.size(); ++f)
    cells_->enter(static_cast<int>(f), positions_, triangles_[f]);
}

TriangleIndex::~TriangleIndex() = default;

bool TriangleIndex::crosses_any(const std::vector<Triangle>& ts,
                                const std::vector<int>& skip) const {
  // The new triangles among themselves: a collapse's or a move's ring can fold through
  // itself, and its old faces are in `skip`.
  for (std::size_t i = 0; i < ts.size(); ++i)
    for (std::size_t j = i + 1; j < ts.size(); ++j)
      if (triangles_cross(positions_, ts[i], ts[j])) return true;
  return !ts.empty() && cells_->crosses(positions_, triangles_, ts.data(), ts.size(), skip);
}

bool TriangleIndex::crosses_any(const Triangle& t, const std::vector<int>& skip) const {
  return cells_->crosses(positions_, triangles_, &t, 1, skip);
}

void TriangleIndex::remove(int face) {
  if (face >= static_cast<int>(cells_->live.size()) || !cells_->live[face]) return;
  cells_->leave(face);
  for (int c : triangles_[face]) --cells_->valence[c];
}

void TriangleIndex::replace(int face, const Triangle& t) {
  remove(face);
  if (face >= static_cast<int>(triangles_.size())) triangles_.resize(face + 1, t);
  cells_->grow_faces(triangles_.size());
  cells_->grow_vertices(positions_.size());
  triangles_[face] = t;
  for (int c : t) ++cells_->valence[c];
  cells_->enter(face, positions_, t);
  cells_->rebuild_if_stale(positions_, triangles_);
}

}  // namespace refine
