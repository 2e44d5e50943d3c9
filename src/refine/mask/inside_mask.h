#pragma once
// The binary inside-mask of a volume (one byte per voxel: 1 inside, 0 outside), on which the
// topology of an initial mesh is controlled before its iso-surface is made.
//
// Connectivity: the iso-surface is made by marching tetrahedra over the Kuhn split of every
// cube (six tetrahedra around the diagonal from corner (0,0,0) to (1,1,1)). The region it
// bounds on either side is, up to deformation, the simplicial complex spanned by the grid
// points of that side, so two voxels of the same side are connected exactly when they share
// a tetrahedron edge: the 14 neighbours +-(1,0,0), +-(0,1,0), +-(0,0,1), +-(1,1,0),
// +-(1,0,1), +-(0,1,1), +-(1,1,1) (not the other face and body diagonals). The split treats
// inside and outside alike, so the same 14-neighbourhood holds for both; components counted
// with it are the surface's, and a cavity filled with it is one of the surface's own walls.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class Volume;

struct InsideMask {
  std::array<int, 3> size{0, 0, 0};
  Vec3 spacing{1, 1, 1};  // mm per voxel along each grid axis (distances are measured in mm)
  std::vector<std::uint8_t> inside;

  InsideMask() = default;
  InsideMask(std::array<int, 3> size_, Vec3 spacing_)
      : size(size_),
        spacing(spacing_),
        inside(static_cast<std::size_t>(size_[0]) * size_[1] * size_[2], 0) {}

  std::size_t offset(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * size[1] + j) * size[0] + i;
  }
  bool contains(int i, int j, int k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < size[0] && j < size[1] && k < size[2];
  }
  // Beyond the grid counts as outside, as for the iso-surface.
  bool at(int i, int j, int k) const { return contains(i, j, k) && inside[offset(i, j, k)]; }
  std::size_t count_inside() const;
};

// The 14 neighbours of the Kuhn split (see above), as grid offsets.
extern const std::array<std::array<int, 3>, 14> kKuhnNeighbours;

// Inside: voxel value >= threshold (or <= with `inside_below`).
InsideMask threshold_mask(const Volume& field, double threshold, bool inside_below);

}  // namespace refine
