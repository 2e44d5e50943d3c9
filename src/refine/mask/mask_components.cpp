#include "refine/mask/mask_components.h"

#include <cstdint>
#include <vector>

namespace refine {
namespace {

// Depth-first flood fill over one side of the mask, with an explicit stack (components of a
// 512^3 scan are far too deep for recursion). `seen` tags the voxels reached so far with the
// tag of the fill that reached them (never 0).
class Flood {
 public:
  Flood(const InsideMask& m, bool side) : m_(m), side_(side), seen_(m.inside.size(), 0) {}

  bool unseen(std::size_t v) const { return !seen_[v] && bool(m_.inside[v]) == side_; }

  std::uint8_t tag(std::size_t v) const { return seen_[v]; }

  // Tags the component of voxel `start` (unseen, of the side); returns its voxel count.
  std::size_t fill(std::size_t start, std::uint8_t tag = 1) {
    const auto& n = m_.size;
    const std::size_t nx = n[0], nxy = nx * n[1];
    std::size_t count = 0;
    seen_[start] = tag;
    stack_.push_back(start);
    while (!stack_.empty()) {
      const std::size_t v = stack_.back();
      stack_.pop_back();
      ++count;
      const int i = static_cast<int>(v % nx), j = static_cast<int>(v / nx % n[1]),
                k = static_cast<int>(v / nxy);
      for (const auto& d : kKuhnNeighbours) {
        const int a = i + d[0], b = j + d[1], c = k + d[2];
        if (!m_.contains(a, b, c)) continue;
        const std::size_t w = m_.offset(a, b, c);
        if (unseen(w)) {
          seen_[w] = tag;
          stack_.push_back(w);
        }
      }
    }
    return count;
  }

  // Fills the components of every unseen voxel of the side on the grid's border.
  void fill_from_border() {
    const auto& n = m_.size;
    for (int k = 0; k < n[2]; ++k)
      for (int j = 0; j < n[1]; ++j)
        for (int i = 0; i < n[0]; ++i) {
          const bool border =
              i == 0 || j == 0 || k == 0 || i == n[0] - 1 || j == n[1] - 1 || k == n[2] - 1;
          if (!border) {
            i = n[0] - 2;  // jump to the last voxel of the row
            continue;
          }
          const std::size_t v = m_.offset(i, j, k);
          if (unseen(v)) fill(v);
        }
  }

 private:
  const InsideMask& m_;
  bool side_;
  std::vector<std::uint8_t> seen_;
  std::vector<std::size_t> stack_;
};

}  // namespace

int count_components(const InsideMask& mask, bool inside) {
  Flood flood(mask, inside);
  int components = 0;
  if (!inside) {
    flood.fill_from_border();
    components = 1;  // the outside beyond the grid, with everything it reaches
  }
  for (std::size_t v = 0; v < mask.inside.size(); ++v)
    if (flood.unseen(v)) {
      flood.fill(v);
      ++components;
    }
  return components;
}

CavityCount fill_cavities(InsideMask& mask) {
  Flood flood(mask, false);
  flood.fill_from_border();
  CavityCount out;
  constexpr std::uint8_t kCavity = 2;
  for (std::size_t v = 0; v < mask.inside.size(); ++v)
    if (flood.unseen(v)) {
      out.voxels += flood.fill(v, kCavity);
      ++out.cavities;
    }
  if (out.cavities)
    for (std::size_t v = 0; v < mask.inside.size(); ++v)
      if (flood.tag(v) == kCavity) mask.inside[v] = 1;
  return out;
}

}  // namespace refine
