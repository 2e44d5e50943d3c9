#pragma once
// The pairs within a hub's group (surface_grid.h) by the directions their triangles span from
// the hub. Two triangles with the hub as a common corner can meet elsewhere only on a ray from
// it that both span, and a triangle (h, a, b) spans the directions of the arc from a - h to
// b - h on the unit sphere: a pair whose arcs are apart does not cross. A fan of N triangles is
// N short arcs along one curve, so binned in cells about an arc long a triangle meets its few
// neighbours; binned in space, each cell near the fan's far edges held N^(2/3) of them.
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/visit_marks.h"

namespace refine {

class HubDirections {
 public:
  // Holds `set`'s faces that have a hub.
  explicit HubDirections(const GridTriangles& set);

  // fn(g), once each, for every held face g of group `hub` whose arc comes within a cell of
  // q's, q being a triangle with `hub` as a corner. Safe to call from several threads at once.
  template <class Fn>
  void near(const TrianglePoints& q, const Triangle& corners, int hub, Fn&& fn) const {
    const auto group = groups_.find(hub);
    if (group == groups_.end()) return;
    const Group& g = group->second;
    VisitMarks visit = VisitMarks::begin<HubDirections>(faces_);
    auto report = [&](int face) {
      if (visit.first_time(face)) fn(face);
    };
    const Arc arc = arc_of(q, corners, hub);
    if (arc.wide) {
      for (int face : g.all) report(face);
      return;
    }
    // The cell comes from the held faces' arcs (a few in a guard round's subset), the query
    // from anywhere: past as many pieces as the group has faces, testing them all is cheaper.
    if (arc.angle / g.cell > std::max<double>(64, static_cast<double>(g.all.size()))) {
      for (int face : g.all) report(face);
      return;
    }
    for (int face : g.wide) report(face);
    for (const std::uint64_t key : cell_keys(arc, g.cell, hub)) {
      auto range =
          std::equal_range(entries_.begin(), entries_.end(), std::pair<std::uint64_t, int>{key, -1},
                           [](const auto& a, const auto& b) { return a.first < b.first; });
      for (auto it = range.first; it != range.second; ++it) report(it->second);
    }
  }

 private:
  // The directions from the hub to t's other two corners. Wide: t spans no arc shorter than
  // a half circle (a corner at the hub's place, or the hub on the opposite edge), and so is
  // taken to span every direction.
  struct Arc {
    Vec3 from, to;
    double angle = 0;
    bool wide = false;
  };
  static Arc arc_of(const TrianglePoints& t, const Triangle& corners, int hub);
  // The cells (hashed with the hub: a collision only adds candidates) within which the arc
  // lies, in a grid of edge `cell` over the unit sphere's box.
  static std::vector<std::uint64_t> cell_keys(const Arc& arc, double cell, int hub);

  struct Group {
    double cell = 1;
    std::vector<int> wide, all;
  };

  std::unordered_map<int, Group> groups_;
  std::vector<std::pair<std::uint64_t, int>> entries_;  // (cell key, face), sorted
  std::size_t faces_ = 0;
};

}  // namespace refine
