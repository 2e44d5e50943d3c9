#include "refine/volume/noise_estimate.h"

#include <algorithm>
#include <cmath>
#include <variant>
#include <vector>

namespace refine {

double estimate_noise_sd(const Volume& v, std::size_t max_samples) {
  const auto& size = v.size();
  if (size[0] < 3) return 0;
  const std::size_t interior = v.voxel_count() / size[0] * (size[0] - 2);
  const std::size_t stride =
      std::max<std::size_t>(1, interior / std::max<std::size_t>(max_samples, 1));
  std::vector<float> second;
  second.reserve(interior / stride + 1);
  std::visit(
      [&](const auto& d) {
        // Interior voxel number i runs over the rows, skipping each row's two end voxels.
        for (std::size_t i = 0; i < interior; i += stride) {
          const std::size_t row = i / (size[0] - 2), x = i % (size[0] - 2) + 1;
          const std::size_t o = row * size[0] + x;
          const float left = d[o - 1], centre = d[o], right = d[o + 1];
          second.push_back(std::abs(left - 2 * centre + right));
        }
      },
      v.voxels());
  if (second.empty()) return 0;
  std::nth_element(second.begin(), second.begin() + second.size() / 2, second.end());
  return 1.4826 * second[second.size() / 2] / std::sqrt(6.0);
}

}  // namespace refine
