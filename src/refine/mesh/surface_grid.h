#pragma once
// The broad phase of the crossing checks (mesh_checks.h, crossing_guard.h): triangles binned in
// a uniform grid by the cells their surface passes through, not by their boxes. A needle from a
// pole of valence N to the far side of the mesh has a box that holds much of the mesh; binned by
// boxes, every one of the pole's triangles met every other (a double cone of valence 16,000:
// 29 s for ED alone). Binned by their surface, two needles of one fan meet only near the pole,
// and there they share it: a pair of triangles with a common corner crosses only where the edge
// of one opposite that corner meets the other (triangle_intersection.h). So the triangles of
// each hub (a vertex of high valence) are a group: a query skips its own group's entries in a
// cell at once, and finds the pairs within its group by their directions from the hub
// (hub_directions.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/cell_raster.h"
#include "refine/mesh/triangle_soup.h"
#include "refine/mesh/visit_marks.h"

namespace refine {

TrianglePoints points_at(const std::vector<Vec3>& positions, const Triangle& t);
// The segment of t opposite its corner `hub` (which must be one of t's), as a flat triangle.
TrianglePoints opposite_edge(const TrianglePoints& t, const Triangle& corners, int hub);

// The hub of each triangle: its corner of highest valence (ties: the lower number) where that
// valence is at least kHubValence, else -1.
constexpr int kHubValence = 32;
std::vector<int> hub_of_triangles(const std::vector<Triangle>& triangles, std::size_t vertices);
// The same for one triangle, given every vertex's valence.
inline int hub_of(const Triangle& t, const std::vector<int>& valence) {
  int best = -1;
  for (int c : t)
    if (valence[c] >= kHubValence &&
        (best < 0 || valence[c] > valence[best] || (valence[c] == valence[best] && c < best)))
      best = c;
  return best;
}

// A cell edge for the triangles: about one edge length for a mesh of even triangles (1.5 times
// the square root of the mean area), finer for needles; the grid coarsens it where the cells
// would outnumber about 8 per triangle.
double grid_cell_size(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles);

// The triangles a grid holds: `faces` of `triangles`, at `positions`.
struct GridTriangles {
  const std::vector<Vec3>& positions;
  const std::vector<Triangle>& triangles;
  const std::vector<int>& faces;
  const std::vector<int>& hub;  // by face: hub_of_triangles
  TrianglePoints points(int f) const { return points_at(positions, triangles[f]); }
};

class SurfaceGrid {
 public:
  // Holds each triangle by its surface. Queries report face numbers. `threads` as in
  // parallel_for: the grid does not depend on it.
  SurfaceGrid(const GridTriangles& set, double cell, int threads = 1);

  // fn(g) once for every face g sharing a cell with `t`, except those of group `skip` (-1: none
  // skipped). Safe to call from several threads at once.
  template <class Fn>
  void near(const TrianglePoints& t, int skip, Fn&& fn) const {
    VisitMarks visit = VisitMarks::begin<SurfaceGrid>(faces_);
    raster_.for_cells(t, [&](std::size_t c) {
      for (std::size_t i = start_[c]; i < start_[c + 1]; ++i) {
        const Entry& e = entries_[i];
        if (skip >= 0 && e.group == skip) {
          i = end_of_group(i, c);
          continue;
        }
        if (visit.first_time(e.face)) fn(e.face);
      }
    });
  }

 private:
  struct Entry {
    int group, face;  // sorted by group within each cell
  };
  std::size_t end_of_group(std::size_t i, std::size_t cell) const;  // the run's last entry

  CellRaster raster_;
  std::vector<std::uint32_t> start_;  // cell -> its entries
  std::vector<Entry> entries_;
  std::size_t faces_ = 0;
};

}  // namespace refine
