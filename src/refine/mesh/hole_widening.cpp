// Widening a hole no patch of which fits (hole_filling.cpp): decimation and the repair's
// splitting of non-manifold edges leave holes whose rim is folded over them, so that every
// patch of the hole itself cuts through the rim.
#include <algorithm>
#include <stdexcept>
#include <unordered_set>

#include "refine/mesh/hole_patch.h"
#include "refine/mesh/topology.h"

namespace refine::hole_detail {
namespace {

// A band that takes in more triangles than this (a hole among many) is not made.
constexpr std::size_t kMaxBandTriangles = 2000;

}  // namespace

TriangleAdjacency::TriangleAdjacency(const TriangleSoup& mesh) : at_vertex(mesh.positions.size()) {
  along.reserve(3 * mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    for (int c = 0; c < 3; ++c) {
      at_vertex[t[c]].push_back(static_cast<int>(f));
      along[directed_key(t[c], t[(c + 1) % 3])] = static_cast<int>(f);
    }
  }
}

int TriangleAdjacency::triangle_along(int a, int b) const {
  const auto it = along.find(directed_key(a, b));
  return it == along.end() ? -1 : it->second;
}

std::optional<WidenedHole> widen_hole(const TriangleSoup& mesh, const TriangleAdjacency& adjacency,
                                      const HoleMap& holes_around, int hole, int rings) {
  std::unordered_set<int> band, corners;
  auto take_fans = [&](const std::vector<int>& vertices) {
    for (const int v : vertices)
      for (const int f : adjacency.at_vertex[v])
        if (band.insert(f).second)
          for (const int c : mesh.triangles[f]) corners.insert(c);
  };
  take_fans(holes_around.corners[hole]);
  for (int r = 1; r < rings; ++r) take_fans(std::vector<int>(corners.begin(), corners.end()));
  // A hole the band reaches is taken in whole: the fans of all its corners.
  std::unordered_set<int> holes{hole};
  for (bool grew = true; grew;) {
    grew = false;
    for (const int v : std::vector<int>(corners.begin(), corners.end())) {
      const int h = holes_around.at_vertex[v];
      if (h < 0 || holes.count(h)) continue;
      if (holes_around.closed[h]) return std::nullopt;
      holes.insert(h);
      take_fans(holes_around.corners[h]);
      grew = true;
    }
    if (band.size() > kMaxBandTriangles) return std::nullopt;
  }
  for (const int f : band)
    if (holes_around.gone[f]) return std::nullopt;  // another widened hole's band
  std::unordered_set<std::uint64_t> edges;          // undirected
  WidenedHole w;
  std::unordered_map<int, int> next;
  for (const int f : band) {
    const Triangle& t = mesh.triangles[f];
    for (int c = 0; c < 3; ++c) {
      const int a = t[c], b = t[(c + 1) % 3];
      edges.insert(directed_key(std::min(a, b), std::max(a, b)));
      const int g = adjacency.triangle_along(b, a);
      if (g < 0) continue;  // a hole's
      // The rim: an edge whose other side stays. The triangle there runs it b -> a, the kept
      // mesh's boundary edge; a vertex on two such edges would pinch the patch.
      if (band.count(g)) continue;
      if (holes_around.gone[g] || !next.emplace(b, a).second) return std::nullopt;
      for (const int x : mesh.triangles[g])
        if (x != a && x != b) w.third[b] = x;
    }
  }
  // A disk with the holes cut out (Euler characteristic 1 - holes) whose rim is one loop:
  // filling the rim then adds what filling each hole would (one per hole).
  const long euler = static_cast<long>(corners.size()) - static_cast<long>(edges.size()) +
                     static_cast<long>(band.size());
  if (euler != 1 - static_cast<long>(holes.size()) || next.size() < 3) return std::nullopt;
  const int start = std::min_element(next.begin(), next.end())->first;  // a fixed order
  for (int v = start;;) {
    w.loop.push_back(v);
    v = next.at(v);
    if (v == start) break;
    if (!next.count(v) || w.loop.size() > next.size()) return std::nullopt;  // the rim is open
  }
  if (w.loop.size() != next.size()) return std::nullopt;  // more than one rim
  w.replaced.assign(band.begin(), band.end());
  std::sort(w.replaced.begin(), w.replaced.end());
  w.holes.assign(holes.begin(), holes.end());
  std::sort(w.holes.begin(), w.holes.end());
  return w;
}

int drop_replaced(TriangleSoup& mesh, const std::vector<char>& gone,
                  std::vector<int>& cap_vertices) {
  // -1: a corner of a gone triangle, unless a kept one uses it too; 0 any other vertex.
  std::vector<int> number(mesh.positions.size(), 0);
  std::vector<Triangle> kept;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    if (f < gone.size() && gone[f])
      for (const int c : mesh.triangles[f]) number[c] = -1;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    if (!(f < gone.size() && gone[f])) {
      kept.push_back(mesh.triangles[f]);
      for (const int c : mesh.triangles[f]) number[c] = 0;
    }
  mesh.triangles = std::move(kept);
  std::vector<Vec3> positions;
  for (std::size_t v = 0; v < number.size(); ++v)
    if (number[v] == 0) {
      number[v] = static_cast<int>(positions.size());
      positions.push_back(mesh.positions[v]);
    }
  const int dropped = static_cast<int>(mesh.positions.size() - positions.size());
  mesh.positions = std::move(positions);
  for (Triangle& t : mesh.triangles)
    for (int& c : t) c = number[c];
  for (int& v : cap_vertices) {
    if (number[v] < 0) throw std::logic_error("drop_replaced: a cap's vertex in a band");
    v = number[v];
  }
  return dropped;
}

}  // namespace refine::hole_detail
