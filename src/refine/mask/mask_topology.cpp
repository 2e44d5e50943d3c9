#include "refine/mask/mask_topology.h"

#include <array>
#include <numeric>
#include <vector>

#include "refine/core/parallel.h"
#include "refine/mask/mask_components.h"

namespace refine {
namespace {

// The simplices of the Kuhn split, each counted once at its smallest corner p: a simplex is a
// chain p < p + a < p + a + b < ... of corners of the cube at p, adding disjoint sets of axes.
// Axis sets as bit masks (1: x, 2: y, 4: z).
constexpr std::array<int, 7> kEdges = {1, 2, 4, 3, 5, 6, 7};  // p + a
// p + a, p + a + b for the 12 ordered pairs of disjoint non-empty sets a, b.
constexpr std::array<std::array<int, 2>, 12> kTriangles = {{{1, 3},
                                                            {1, 5},
                                                            {2, 3},
                                                            {2, 6},
                                                            {4, 5},
                                                            {4, 6},
                                                            {1, 7},
                                                            {2, 7},
                                                            {4, 7},
                                                            {3, 7},
                                                            {5, 7},
                                                            {6, 7}}};
// p + a, p + a + b, p + (1,1,1) for the 6 orders of the three axes.
constexpr std::array<std::array<int, 2>, 6> kTetrahedra = {
    {{1, 3}, {1, 5}, {2, 3}, {2, 6}, {4, 5}, {4, 6}}};

}  // namespace

MaskTopology mask_topology(const InsideMask& mask, int threads) {
  const auto& n = mask.size;
  // chi(K) restricted to the simplices whose smallest corner lies in slice k.
  std::vector<std::int64_t> slice_euler(n[2], 0);
  parallel_for(n[2], threads, [&](std::size_t kk) {
    const int k = static_cast<int>(kk);
    std::int64_t chi = 0;
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        if (!mask.inside[mask.offset(i, j, k)]) continue;
        bool corner[8];
        for (int c = 1; c < 8; ++c)
          corner[c] = mask.at(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2));
        chi += 1;
        for (int a : kEdges) chi -= corner[a];
        for (const auto& t : kTriangles) chi += corner[t[0]] && corner[t[1]];
        for (const auto& t : kTetrahedra) chi -= corner[t[0]] && corner[t[1]] && corner[7];
      }
    slice_euler[kk] = chi;
  });
  MaskTopology t;
  t.euler = std::accumulate(slice_euler.begin(), slice_euler.end(), std::int64_t{0});
  t.objects = count_components(mask, true);
  t.cavities = count_components(mask, false) - 1;
  t.surfaces = t.objects + t.cavities;
  t.genus = t.surfaces - t.euler;
  return t;
}

}  // namespace refine
