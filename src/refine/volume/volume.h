#pragma once
// A 3D scalar volume in physical space: float voxels, spacing (mm), origin (mm) and an
// orthonormal direction matrix, exactly as ITK defines physical space:
//   world = origin + direction * diag(spacing) * index     (LPS millimetres).
// Plain data, no ITK: everything downstream works in world coordinates through this class.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

class Volume {
 public:
  Volume() = default;
  Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction);
  // Geometry for voxels already read into `voxels` (size[0] * size[1] * size[2] of them).
  Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction,
         std::vector<float>&& voxels);

  const std::array<int, 3>& size() const { return size_; }
  const Vec3& spacing() const { return spacing_; }
  const Vec3& origin() const { return origin_; }
  const Mat3& direction() const { return direction_; }
  std::size_t voxel_count() const { return data_.size(); }

  float& at(int i, int j, int k) { return data_[offset(i, j, k)]; }
  float at(int i, int j, int k) const { return data_[offset(i, j, k)]; }
  std::vector<float>& data() { return data_; }
  const std::vector<float>& data() const { return data_; }

  // Continuous index <-> world (mm). Index (0,0,0) is the centre of the first voxel.
  Vec3 index_to_world(const Vec3& index) const;
  Vec3 world_to_index(const Vec3& world) const;
  // True when the continuous index lies within `margin` voxels inside the sampled grid.
  bool contains_index(const Vec3& index, double margin = 0.0) const;

  double min_spacing() const;
  double max_spacing() const;

  std::size_t offset(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * size_[1] + j) * size_[0] + i;
  }

 private:
  std::array<int, 3> size_{0, 0, 0};
  Vec3 spacing_{1, 1, 1};
  Vec3 origin_{0, 0, 0};
  Mat3 direction_ = identity3();
  std::vector<float> data_;
};

// Throws InvalidInput (naming `source`) unless spacing is finite and positive, the direction
// matrix is orthonormal, the origin is finite and every voxel is finite.
void validate_volume(const Volume& v, const std::string& source);

}  // namespace refine
