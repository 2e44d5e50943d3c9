#include "refine/mask/morphology.h"

#include <vector>

#include "refine/mask/distance_transform.h"

namespace refine {
namespace {

// A voxel at exactly r belongs to the ball: a relative tolerance absorbs the float rounding
// of the squared distances.
double ball_squared(double r_mm) {
  return r_mm * r_mm * (1 + 1e-6);
}

// The mask after dilation by r (`grow`) or erosion by r.
void dilate_or_erode(InsideMask& mask, double r_mm, bool grow, int threads) {
  const std::vector<float> d = squared_distance_mm(mask, grow, threads);
  const double r2 = ball_squared(r_mm);
  for (std::size_t v = 0; v < d.size(); ++v) mask.inside[v] = grow ? d[v] <= r2 : d[v] > r2;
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
