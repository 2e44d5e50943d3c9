#include "refine/mask/morphology.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "refine/mask/distance_transform.h"

namespace refine {
namespace {

// A voxel at exactly r belongs to the ball: a relative tolerance absorbs the float rounding
// of the squared distances.
double ball_squared(double r_mm) {
  return r_mm * r_mm * (1 + 1e-6);
}

// The voxels [lo, hi] per axis (inclusive) holding every inside voxel, grown by `margin`
// and clipped to the grid; lo > hi when nothing is inside.
struct VoxelBox {
  std::array<int, 3> lo, hi;
  bool empty() const { return lo[0] > hi[0]; }
  int size(int axis) const { return hi[axis] - lo[axis] + 1; }
};

VoxelBox inside_box(const InsideMask& m, const std::array<int, 3>& margin) {
  VoxelBox b{{m.size[0], m.size[1], m.size[2]}, {-1, -1, -1}};
  for (int k = 0; k < m.size[2]; ++k)
    for (int j = 0; j < m.size[1]; ++j) {
      const std::uint8_t* row = &m.inside[m.offset(0, j, k)];
      for (int i = 0; i < m.size[0]; ++i)
        if (row[i]) {
          const int at[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            b.lo[a] = std::min(b.lo[a], at[a]);
            b.hi[a] = std::max(b.hi[a], at[a]);
          }
        }
    }
  if (b.hi[0] < 0) return b;
  for (int a = 0; a < 3; ++a) {
    b.lo[a] = std::max(0, b.lo[a] - margin[a]);
    b.hi[a] = std::min(m.size[a] - 1, b.hi[a] + margin[a]);
  }
  return b;
}

// The mask after dilation by r (`grow`) or erosion by r, computed in the box around the
// inside only (a small object in a large scan costs its box, not the scan): beyond the box's
// margin of r, no voxel is within r of the inside, so dilation leaves it outside; erosion
// needs a margin of one voxel, an outside layer that is nearer to every voxel in the box
// than any outside voxel beyond it (or the grid's border, beyond which is neither side).
void dilate_or_erode(InsideMask& mask, double r_mm, bool grow, int threads) {
  std::array<int, 3> margin{1, 1, 1};
  if (grow)
    for (int a = 0; a < 3; ++a) margin[a] = static_cast<int>(std::ceil(r_mm / mask.spacing[a])) + 1;
  const VoxelBox box = inside_box(mask, margin);
  if (box.empty()) return;  // nothing inside: nothing to grow or to erode
  InsideMask sub({box.size(0), box.size(1), box.size(2)}, mask.spacing);
  for (int k = 0; k < box.size(2); ++k)
    for (int j = 0; j < box.size(1); ++j)
      std::copy_n(&mask.inside[mask.offset(box.lo[0], box.lo[1] + j, box.lo[2] + k)], box.size(0),
                  &sub.inside[sub.offset(0, j, k)]);
  const std::vector<float> d = squared_distance_mm(sub, grow, threads);
  const double r2 = ball_squared(r_mm);
  for (std::size_t v = 0; v < d.size(); ++v) sub.inside[v] = grow ? d[v] <= r2 : d[v] > r2;
  for (int k = 0; k < box.size(2); ++k)
    for (int j = 0; j < box.size(1); ++j)
      std::copy_n(&sub.inside[sub.offset(0, j, k)], box.size(0),
                  &mask.inside[mask.offset(box.lo[0], box.lo[1] + j, box.lo[2] + k)]);
}

// Closing (dilation first) or opening (erosion first); returns how many voxels changed.
// Closing only adds voxels and opening only removes them (see morphology.h), so the change
// is the difference of the counts, without a copy of the mask.
std::size_t dilate_and_erode(InsideMask& mask, double r_mm, bool dilate_first, int threads) {
  if (!(r_mm > 0)) return 0;
  const std::size_t before = mask.count_inside();
  dilate_or_erode(mask, r_mm, dilate_first, threads);
  dilate_or_erode(mask, r_mm, !dilate_first, threads);
  const std::size_t after = mask.count_inside();
  return dilate_first ? after - before : before - after;
}

}  // namespace

std::size_t close_mask(InsideMask& mask, double r_mm, int threads) {
  return dilate_and_erode(mask, r_mm, true, threads);
}

std::size_t open_mask(InsideMask& mask, double r_mm, int threads) {
  return dilate_and_erode(mask, r_mm, false, threads);
}

}  // namespace refine
