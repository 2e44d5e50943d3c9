#include "refine/phantom/mesh_spoiling.h"

#include <cmath>
#include <map>

namespace refine::phantom_detail {

double Rng::normal() {
  double u1 = uniform();
  while (u1 <= 0) u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

void random_convex_flips(TriangleSoup& m, double fraction, Rng& rng) {
  std::map<std::pair<int, int>, int> face_of;  // directed edge -> face
  auto add_edges = [&](int face) {
    for (int q = 0; q < 3; ++q)
      face_of[{m.triangles[face][q], m.triangles[face][(q + 1) % 3]}] = face;
  };
  auto drop_edges = [&](int face) {
    for (int q = 0; q < 3; ++q)
      face_of.erase({m.triangles[face][q], m.triangles[face][(q + 1) % 3]});
  };
  for (std::size_t f = 0; f < m.triangles.size(); ++f) add_edges(static_cast<int>(f));
  std::vector<int> valence(m.positions.size(), 0);
  for (const auto& [edge, face] : face_of) ++valence[edge.first];
  const int flips = static_cast<int>(fraction * m.triangles.size() * 1.5);
  for (int k = 0; k < flips; ++k) {
    const int f = static_cast<int>(rng.uniform() * m.triangles.size());
    const int c = static_cast<int>(rng.uniform() * 3) % 3;
    const int a = m.triangles[f][c], b = m.triangles[f][(c + 1) % 3];
    const int x = m.triangles[f][(c + 2) % 3];
    const auto g_it = face_of.find({b, a});
    if (g_it == face_of.end()) continue;
    const int g = g_it->second;
    int y = -1;
    for (int d : m.triangles[g])
      if (d != a && d != b) y = d;
    if (valence[a] <= 4 || valence[b] <= 4 || face_of.count({x, y}) || face_of.count({y, x}))
      continue;
    // Only convex quads: the new triangles must face the way the old ones did.
    const auto& P = m.positions;
    const Vec3 n_old = cross(P[b] - P[a], P[x] - P[a]) + cross(P[a] - P[b], P[y] - P[b]);
    if (dot(cross(P[a] - P[x], P[y] - P[x]), n_old) <= 0 ||
        dot(cross(P[b] - P[y], P[x] - P[y]), n_old) <= 0)
      continue;
    drop_edges(f);
    drop_edges(g);
    m.triangles[f] = {x, a, y};
    m.triangles[g] = {y, b, x};
    add_edges(f);
    add_edges(g);
    --valence[a], --valence[b], ++valence[x], ++valence[y];
  }
}

}  // namespace refine::phantom_detail
