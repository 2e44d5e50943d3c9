#include "refine/mesh/hub_directions.h"

#include <algorithm>
#include <cmath>

#include "refine/mesh/topology.h"

namespace refine {
namespace {

std::uint64_t mix(std::uint64_t h) {  // splitmix64's finaliser
  h ^= h >> 30;
  h *= 0xbf58476d1ce4e5b9ULL;
  h ^= h >> 27;
  h *= 0x94d049bb133111ebULL;
  return h ^ (h >> 31);
}

}  // namespace

HubDirections::Arc HubDirections::arc_of(const TrianglePoints& t, const Triangle& corners,
                                         int hub) {
  const int k = corner_of(corners, hub);
  const Vec3 a = t[(k + 1) % 3] - t[k], b = t[(k + 2) % 3] - t[k];
  Arc arc;
  const double la = norm(a), lb = norm(b);
  if (!(la > 0) || !(lb > 0) || !std::isfinite(la) || !std::isfinite(lb)) {
    arc.wide = true;
    return arc;
  }
  arc.from = a * (1 / la), arc.to = b * (1 / lb);
  arc.angle = std::atan2(norm(cross(arc.from, arc.to)), dot(arc.from, arc.to));
  arc.wide = !(arc.angle < M_PI - 1e-6);
  return arc;
}

std::vector<std::uint64_t> HubDirections::cell_keys(const Arc& arc, double cell, int hub) {
  // Pieces of at most a cell, by slerp; every point of a piece is within its sagitta of the
  // chord, and so within the chord's box grown by it (and by far more than any rounding).
  const int pieces = std::max(1, static_cast<int>(std::ceil(arc.angle / cell)));
  const double piece = arc.angle / pieces;
  const double grow = (1 - std::cos(piece / 2)) + 1e-9;
  const double s = std::sin(arc.angle);
  auto at = [&](int i) {
    if (i == 0) return arc.from;
    if (i == pieces) return arc.to;
    const double t = static_cast<double>(i) / pieces;
    if (!(s > 1e-12)) return normalized(arc.from * (1 - t) + arc.to * t);
    return (arc.from * std::sin((1 - t) * arc.angle) + arc.to * std::sin(t * arc.angle)) * (1 / s);
  };
  std::vector<std::uint64_t> keys;
  Vec3 p = at(0);
  for (int i = 1; i <= pieces; ++i) {
    const Vec3 q = at(i);
    long long r[3][2];
    for (int a = 0; a < 3; ++a) {
      r[a][0] = static_cast<long long>(std::floor((std::min(p[a], q[a]) - grow) / cell));
      r[a][1] = static_cast<long long>(std::floor((std::max(p[a], q[a]) + grow) / cell));
    }
    for (long long z = r[2][0]; z <= r[2][1]; ++z)
      for (long long y = r[1][0]; y <= r[1][1]; ++y)
        for (long long x = r[0][0]; x <= r[0][1]; ++x)
          keys.push_back(
              mix(mix(mix(mix(static_cast<std::uint64_t>(hub)) ^ static_cast<std::uint64_t>(x)) ^
                      static_cast<std::uint64_t>(y)) ^
                  static_cast<std::uint64_t>(z)));
    p = q;
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

HubDirections::HubDirections(const GridTriangles& set) : faces_(set.triangles.size()) {
  // A group's cell: twice its mean arc (a fan's: two of its triangles' angles at the hub).
  std::unordered_map<int, std::pair<double, int>> angles;  // hub -> sum, count
  std::vector<std::pair<int, Arc>> arcs;
  for (const int f : set.faces) {
    const int hub = set.hub[f];
    if (hub < 0) continue;
    const Arc arc = arc_of(set.points(f), set.triangles[f], hub);
    Group& g = groups_[hub];
    g.all.push_back(f);
    if (arc.wide) {
      g.wide.push_back(f);
      continue;
    }
    auto& [sum, count] = angles[hub];
    sum += arc.angle, ++count;
    arcs.push_back({f, arc});
  }
  for (auto& [hub, g] : groups_) {
    const auto it = angles.find(hub);
    if (it != angles.end())
      g.cell = std::clamp(2 * it->second.first / it->second.second, 1e-7, 1.0);
  }
  for (const auto& [f, arc] : arcs) {
    const int hub = set.hub[f];
    for (const std::uint64_t key : cell_keys(arc, groups_[hub].cell, hub))
      entries_.push_back({key, f});
  }
  std::sort(entries_.begin(), entries_.end());
}

}  // namespace refine
