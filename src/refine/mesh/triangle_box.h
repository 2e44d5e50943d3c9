#pragma once
// A triangle's axis-aligned box: the crossing checks' first, cheapest test.
#include <algorithm>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

struct Box {
  Vec3 lo, hi;
};

inline bool overlaps(const Box& a, const Box& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
         a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}

inline Box box_of(const std::vector<Vec3>& p, const Triangle& t) {
  Box b{p[t[0]], p[t[0]]};
  for (int c : t)
    for (int a = 0; a < 3; ++a)
      b.lo[a] = std::min(b.lo[a], p[c][a]), b.hi[a] = std::max(b.hi[a], p[c][a]);
  return b;
}

}  // namespace refine
