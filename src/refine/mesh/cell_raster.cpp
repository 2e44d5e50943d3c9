#include "refine/mesh/cell_raster.h"

namespace refine {

CellRaster::CellRaster(Vec3 lo, Vec3 hi, double cell, double cells_wanted) : cell_(cell), lo_(lo) {
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(lo_[a]) || !std::isfinite(hi[a])) lo_[a] = hi[a] = 0;
  // Sized in doubles first, so that a far-flung vertex cannot overflow the integer counts.
  auto cells_along = [&](int a) { return std::floor((hi[a] - lo_[a]) / cell_) + 1; };
  while (!(cells_along(0) * cells_along(1) * cells_along(2) <= cells_wanted &&
           std::max({cells_along(0), cells_along(1), cells_along(2)}) < (1 << 21)))
    cell_ *= 1.5;
  for (int a = 0; a < 3; ++a) dim_[a] = static_cast<long long>(cells_along(a));
}

long long CellRaster::axis_cell(double x, int a) const {
  const double c = (x - lo_[a]) / cell_;
  if (!(c > 0)) return 0;
  return std::min(static_cast<long long>(std::min(c, 9e15)), dim_[a] - 1);
}

std::vector<TrianglePoints>& CellRaster::pieces() {
  thread_local std::vector<TrianglePoints> stack;
  return stack;
}

std::size_t CellRaster::cut_into_strips(const TrianglePoints& p, int shortest, double length,
                                        std::vector<TrianglePoints>& stack) const {
  const Vec3 &apex = p[(shortest + 2) % 3], &a = p[shortest], &b = p[(shortest + 1) % 3];
  const std::size_t strips =
      static_cast<std::size_t>(std::min(std::ceil(length / cell_), double{kMaxSplits}));
  // The cuts' ends on the sides from the apex; the last is the corner itself, not a rounding
  // of it.
  auto at = [&](std::size_t i, const Vec3& corner) {
    return i == strips ? corner : apex + (corner - apex) * (static_cast<double>(i) / strips);
  };
  for (std::size_t i = 0; i < strips; ++i) {
    const Vec3 a0 = at(i, a), b0 = at(i, b), a1 = at(i + 1, a), b1 = at(i + 1, b);
    stack.push_back({a0, a1, b1});
    if (i > 0) stack.push_back({a0, b1, b0});  // the first strip is a triangle
  }
  return 2 * strips - 1;
}

}  // namespace refine
