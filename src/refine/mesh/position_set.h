#pragma once
// Vertices known by their exact places. The soup-level repairs (hole filling and widening, the
// crossings' excision, slit zipping) renumber vertices and drop some, but never move the ones
// they keep: a flag such as "on a scan cap" follows a vertex through them by its position.
#include <array>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class PositionSet {
 public:
  PositionSet() = default;
  // The places of the positions whose flag is set (`flags` has one per position).
  PositionSet(const std::vector<Vec3>& positions, const std::vector<char>& flags) {
    if (flags.size() != positions.size())
      throw std::logic_error("PositionSet: " + std::to_string(flags.size()) + " flags for " +
                             std::to_string(positions.size()) + " positions");
    for (std::size_t v = 0; v < positions.size(); ++v)
      if (flags[v]) insert(positions[v]);
  }
  void insert(const Vec3& p) { places_.insert(key(p)); }
  bool contains(const Vec3& p) const { return places_.count(key(p)) > 0; }
  // One flag per position: whether its place is in the set.
  std::vector<char> flags(const std::vector<Vec3>& positions) const {
    std::vector<char> out(positions.size(), 0);
    for (std::size_t v = 0; v < positions.size(); ++v) out[v] = contains(positions[v]);
    return out;
  }

 private:
  static std::array<double, 3> key(const Vec3& p) { return {p.x, p.y, p.z}; }
  std::set<std::array<double, 3>> places_;
};

}  // namespace refine
