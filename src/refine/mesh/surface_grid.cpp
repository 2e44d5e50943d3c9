#include "refine/mesh/surface_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "refine/core/parallel.h"
#include "refine/mesh/topology.h"

namespace refine {

TrianglePoints points_at(const std::vector<Vec3>& positions, const Triangle& t) {
  return {positions[t[0]], positions[t[1]], positions[t[2]]};
}

TrianglePoints opposite_edge(const TrianglePoints& t, const Triangle& corners, int hub) {
  const int k = corner_of(corners, hub);
  return {t[(k + 1) % 3], t[(k + 2) % 3], t[(k + 2) % 3]};
}

std::vector<int> hub_of_triangles(const std::vector<Triangle>& triangles, std::size_t vertices) {
  std::vector<int> valence(vertices, 0);
  for (const Triangle& t : triangles)
    for (int c : t) ++valence[c];
  std::vector<int> hub(triangles.size(), -1);
  for (std::size_t f = 0; f < triangles.size(); ++f) hub[f] = hub_of(triangles[f], valence);
  return hub;
}

double grid_cell_size(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles) {
  double area = 0;
  for (const Triangle& t : triangles)
    area += 0.5 * norm(cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
  const double mean = area / static_cast<double>(std::max<std::size_t>(1, triangles.size()));
  const double cell = 1.5 * std::sqrt(mean);
  return std::isfinite(cell) && cell > 1e-9 ? cell : 1e-9;
}

std::size_t SurfaceGrid::end_of_group(std::size_t i, std::size_t cell) const {
  const int group = entries_[i].group;
  const auto end = entries_.begin() + static_cast<std::ptrdiff_t>(start_[cell + 1]);
  const auto past = std::upper_bound(entries_.begin() + static_cast<std::ptrdiff_t>(i), end, group,
                                     [](int g, const Entry& e) { return g < e.group; });
  return static_cast<std::size_t>(past - entries_.begin()) - 1;
}

SurfaceGrid::SurfaceGrid(const GridTriangles& set, double cell, int threads)
    : faces_(set.triangles.size()) {
  bool first = true, any_group = false;
  Vec3 lo{}, hi{};
  std::size_t count = 0;
  for (const int f : set.faces) {
    ++count;
    any_group = any_group || set.hub[f] >= 0;
    const TrianglePoints t = set.points(f);
    if (first) lo = hi = t[0], first = false;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        lo[a] = std::min(lo[a], t[k][a]), hi[a] = std::max(hi[a], t[k][a]);
  }
  // At most about 8 cells per triangle overall: coarser for sparse, far-flung meshes.
  raster_ = CellRaster(lo, hi, cell, 8.0 * static_cast<double>(count) + 64);
  const std::size_t cells = raster_.cells();
  // Each triangle's cells once (the pieces of a split one overlap), rasterized in blocks of
  // faces on the threads, then placed cell by cell in face order: the same grid for any
  // thread count. The rasterization was most of a serial build (0.1-0.14 s of a 0.35 s guard
  // round over the 512^3 bench's 415k triangles).
  constexpr std::size_t kBlock = 8192;
  const std::size_t nf = set.faces.size();
  // Cells and entries are counted in 32 bits (about 8 cells a triangle; entries are a few per
  // triangle): half the memory traffic of the counting passes over the cells.
  if (cells > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("SurfaceGrid: more cells than 32 bits count");
  std::vector<std::vector<std::pair<std::uint32_t, int>>> hits((nf + kBlock - 1) / kBlock);
  parallel_for(hits.size(), threads, [&](std::size_t block) {
    auto& out = hits[block];
    for (std::size_t i = block * kBlock; i < std::min(nf, (block + 1) * kBlock); ++i) {
      const int f = set.faces[i];
      const std::size_t from = out.size();
      const bool once = raster_.for_cells(set.points(f), [&](std::size_t c) {
        out.push_back({static_cast<std::uint32_t>(c), f});
      });
      if (!once) {
        std::sort(out.begin() + static_cast<std::ptrdiff_t>(from), out.end());
        out.erase(std::unique(out.begin() + static_cast<std::ptrdiff_t>(from), out.end()),
                  out.end());
      }
    }
  });
  std::size_t total = 0;
  for (const auto& block : hits) total += block.size();
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("SurfaceGrid: more entries than 32 bits count");
  start_.assign(cells + 1, 0);
  for (const auto& block : hits)
    for (const auto& h : block) ++start_[h.first + 1];
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  entries_.resize(start_[cells]);
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (const auto& block : hits)
    for (const auto& [c, f] : block) entries_[fill[c]++] = {set.hub[f], f};
  // Sorted by group, so that a query passes over its own group's run at once (without hubs
  // every entry is of group -1).
  if (!any_group) return;
  const auto by_group = [](const Entry& a, const Entry& b) { return a.group < b.group; };
  for (std::size_t c = 0; c < cells; ++c) {
    const auto begin = entries_.begin() + static_cast<std::ptrdiff_t>(start_[c]);
    const auto end = entries_.begin() + static_cast<std::ptrdiff_t>(start_[c + 1]);
    if (!std::is_sorted(begin, end, by_group)) std::stable_sort(begin, end, by_group);
  }
}

}  // namespace refine
