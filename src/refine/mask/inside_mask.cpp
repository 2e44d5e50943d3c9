#include "refine/mask/inside_mask.h"

#include <algorithm>

#include "refine/volume/volume.h"

namespace refine {

const std::array<std::array<int, 3>, 14> kKuhnNeighbours = {{{1, 0, 0},
                                                             {-1, 0, 0},
                                                             {0, 1, 0},
                                                             {0, -1, 0},
                                                             {0, 0, 1},
                                                             {0, 0, -1},
                                                             {1, 1, 0},
                                                             {-1, -1, 0},
                                                             {1, 0, 1},
                                                             {-1, 0, -1},
                                                             {0, 1, 1},
                                                             {0, -1, -1},
                                                             {1, 1, 1},
                                                             {-1, -1, -1}}};

std::size_t InsideMask::count_inside() const {
  return static_cast<std::size_t>(std::count(inside.begin(), inside.end(), std::uint8_t{1}));
}

InsideMask threshold_mask(const Volume& field, double threshold, bool inside_below) {
  InsideMask m(field.size(), field.spacing());
  // Compared in double, as the iso-surface's interpolation compares them.
  for (std::size_t i = 0; i < m.inside.size(); ++i) {
    const double x = field.value(i);
    m.inside[i] = inside_below ? x <= threshold : x >= threshold;
  }
  return m;
}

}  // namespace refine
