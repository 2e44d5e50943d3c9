#pragma once
// Partial-volume bookkeeping for one grid row along axis 0: the renderers find where each
// sub-row enters and leaves an object (exact chords) and add those intervals here; the row
// is added to the voxels once, from double accumulators.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "refine/volume/volume.h"

namespace refine::phantom_detail {

class RowCoverage {
 public:
  explicit RowCoverage(int n) : n_(n), diff_(n + 2), acc_(n) {}

  void clear() {
    std::fill(diff_.begin(), diff_.end(), 0.0);
    std::fill(acc_.begin(), acc_.end(), 0.0);
    any_ = false;
  }

  // Adds `weight` times the covered length of [lo, hi] (index units, within
  // [-0.5, n - 0.5]) to each voxel of the row.
  void add(double lo, double hi, double weight) {
    if (!(hi > lo)) return;
    any_ = true;
    const int i0 = std::clamp(static_cast<int>(std::floor(lo + 0.5)), 0, n_ - 1);
    const int i1 = std::clamp(static_cast<int>(std::floor(hi + 0.5)), 0, n_ - 1);
    if (i0 == i1) {
      acc_[i0] += weight * (hi - lo);
      return;
    }
    acc_[i0] += weight * (i0 + 0.5 - lo);
    acc_[i1] += weight * (hi - (i1 - 0.5));
    diff_[i0 + 1] += weight;  // full voxels i0+1 .. i1-1
    diff_[i1] -= weight;
  }

  // voxels[row + i] += intensity * coverage of voxel i.
  void flush(std::vector<float>& voxels, std::size_t row, double intensity) const {
    if (!any_) return;
    double run = 0;
    for (int i = 0; i < n_; ++i) {
      run += diff_[i];
      voxels[row + i] += static_cast<float>((acc_[i] + run) * intensity);
    }
  }

 private:
  int n_;
  std::vector<double> diff_, acc_;
  bool any_ = false;
};

// Sweeps every grid row along axis 0 and its N x N sub-rows (a midpoint rule over axes 1 and
// 2, N = subsamples): `chords(uy, uz, coverage, weight)` adds the sub-row at continuous
// indices (., uy, uz) where it is inside the object; each row is then added to the voxels.
// `size`: the grid's voxels per axis (the voxels in Volume::offset's order).
template <typename Chords>
void sweep_rows(const std::array<int, 3>& size, int subsamples, std::vector<float>& voxels,
                double intensity, Chords&& chords) {
  const int N = subsamples;
  const double weight = 1.0 / (N * N);
  RowCoverage coverage(size[0]);
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j) {
      coverage.clear();
      for (int sj = 0; sj < N; ++sj)
        for (int sk = 0; sk < N; ++sk)
          chords(j - 0.5 + (sj + 0.5) / N, k - 0.5 + (sk + 0.5) / N, coverage, weight);
      coverage.flush(voxels, (static_cast<std::size_t>(k) * size[1] + j) * size[0], intensity);
    }
}

}  // namespace refine::phantom_detail
