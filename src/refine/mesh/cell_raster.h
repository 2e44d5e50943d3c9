#pragma once
// The cells of a uniform grid that a triangle's surface passes through, for the crossing
// checks' broad phases (surface_grid.h, crossing_guard.h). Binned by its box, a needle from a
// pole of valence N to the far side of the mesh sits in cells that hold much of the mesh;
// binned by its surface, in a row of cells along it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

// A triangle by its corners' places (an edge: two equal corners).
using TrianglePoints = std::array<Vec3, 3>;

class CellRaster {
 public:
  CellRaster() = default;
  // Cells of edge about `cell` over the box lo..hi, the edge grown by half until there are at
  // most `cells_wanted` and at most 2^21 along an axis (so that a far-flung vertex cannot make
  // billions, nor overflow the cell numbers). A box with a non-finite side is one cell.
  CellRaster(Vec3 lo, Vec3 hi, double cell, double cells_wanted);
  std::size_t cells() const { return static_cast<std::size_t>(dim_[0] * dim_[1] * dim_[2]); }

  // Clamped to the grid (never wrapped); NaN goes to the first cell.
  long long axis_cell(double x, int a) const;
  // The cell range of t's box (x0, x1, y0, y1, z0, z1); true where it spans at most two cells
  // along every axis.
  bool cell_range(const TrianglePoints& t, long long (&r)[3][2]) const {
    Vec3 lo = t[0], hi = t[0];
    for (int k = 1; k < 3; ++k)
      for (int a = 0; a < 3; ++a)
        lo[a] = std::min(lo[a], t[k][a]), hi[a] = std::max(hi[a], t[k][a]);
    // Grown by far more than a rounding: the pieces of a split triangle have rounded corners,
    // and their union may leave a seam an ulp wide on which a touching pair meets.
    const double pad = 1e-9 * cell_;
    bool small = true;
    for (int a = 0; a < 3; ++a) {
      r[a][0] = axis_cell(lo[a] - pad, a), r[a][1] = axis_cell(hi[a] + pad, a);
      small = small && r[a][1] - r[a][0] <= 1;
    }
    return small;
  }
  template <class Fn>
  void for_range(const long long (&r)[3][2], Fn& fn) const {
    for (long long z = r[2][0]; z <= r[2][1]; ++z)
      for (long long y = r[1][0]; y <= r[1][1]; ++y)
        for (long long x = r[0][0]; x <= r[0][1]; ++x)
          fn(static_cast<std::size_t>((z * dim_[1] + y) * dim_[0] + x));
  }
  // fn(cell) for the cells the surface of t passes through, each at least once; true where
  // they are just those of its box, each once (a triangle of about a cell: most of them). A
  // larger t is halved at its longest edge until a piece spans at most two cells along every
  // axis, or its edges are shorter than a cell; a needle is first cut across into strips.
  template <class Fn>
  bool for_cells(const TrianglePoints& t, Fn&& fn) const {
    long long r[3][2];
    if (cell_range(t, r)) {
      for_range(r, fn);
      return true;
    }
    // The pieces above `base` are this call's (a callback may query a grid too).
    std::vector<TrianglePoints>& stack = pieces();
    const std::size_t base = stack.size();
    stack.push_back(t);
    std::size_t splits = 0;
    while (stack.size() > base) {
      const TrianglePoints p = stack.back();
      stack.pop_back();
      const bool small = cell_range(p, r);
      int longest = 0, shortest = 0;
      double length = -1, least = 0;
      for (int k = 0; k < 3 && !small; ++k) {
        const double l = norm(p[(k + 1) % 3] - p[k]);
        if (l > length) length = l, longest = k;
        if (k == 0 || l < least) least = l, shortest = k;
      }
      // Shorter than a cell, after kMaxSplits, or with a corner at infinity: the piece's box
      // it is.
      if (small || !(length > cell_) || !std::isfinite(length) || splits > kMaxSplits) {
        for_range(r, fn);
        continue;
      }
      if (least < cell_ && length > 4 * cell_) {
        splits += cut_into_strips(p, shortest, length, stack);
        continue;
      }
      ++splits;
      const int k = longest, j = (longest + 1) % 3;
      TrianglePoints a = p, b = p;
      a[j] = b[k] = (p[k] + p[j]) * 0.5;
      stack.push_back(a);
      stack.push_back(b);
    }
    return false;
  }
  // Cuts a needle (its edge `shortest` under a cell) across, parallel to that edge, into
  // strips about a cell long, two triangles each (the first: one), onto `stack`; returns the
  // pieces made.
  // Halving at the longest edge leaves three needles of half the length per two halvings:
  // (L / cell)^1.58 pieces, where a fan pole's needles (about 70 cells long at valence 32,000)
  // spent most of a crossing check in making and sorting their cells.
  std::size_t cut_into_strips(const TrianglePoints& p, int shortest, double length,
                              std::vector<TrianglePoints>& stack) const;

 private:
  static std::vector<TrianglePoints>& pieces();  // per thread
  static constexpr std::size_t kMaxSplits = 1 << 16;
  double cell_ = 1;
  Vec3 lo_;
  long long dim_[3] = {1, 1, 1};
};

}  // namespace refine
