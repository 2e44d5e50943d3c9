#include "fan_pole.h"

#include <cmath>

namespace refine::bench {

TriangleSoup make_fan_pole_mesh(const Ellipsoid& sphere, int valence) {
  const Vec3 c = sphere.centre;
  const double r = 0.95 * sphere.semi_axes.x, h = 0.95 * sphere.semi_axes.z;
  TriangleSoup m;
  m.positions = {{c.x, c.y, c.z + h}, {c.x, c.y, c.z - h}};
  for (int i = 0; i < valence; ++i) {
    const double a = 2 * M_PI * i / valence;
    m.positions.push_back({c.x + r * std::cos(a), c.y + r * std::sin(a), c.z});
  }
  for (int i = 0; i < valence; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % valence;
    m.triangles.push_back({0, a, b});  // facing outward
    m.triangles.push_back({1, b, a});
  }
  return m;
}

}  // namespace refine::bench
