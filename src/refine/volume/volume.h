#pragma once
// A 3D scalar volume in physical space: voxels in the type the scan stored (float, 8- or
// 16-bit integers), spacing (mm), origin (mm) and an orthonormal direction matrix, exactly as
// ITK defines physical space:
//   world = origin + direction * diag(spacing) * index     (LPS millimetres).
// Plain data, no ITK: everything downstream works in world coordinates through this class.
// Integer voxels stay integers so that a 512 x 512 x 2000 CT is 1 GB, not 2 GB of float;
// their values are exact in float, so every reader that converts (at(), the sampler) sees the
// same numbers as for a float copy of the volume.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "refine/core/vec3.h"

namespace refine {

// The voxel types a Volume holds, in the order of VoxelBuffer's alternatives.
enum class VoxelType { Float32, Int16, UInt16, UInt8, Int8 };

using VoxelBuffer =
    std::variant<std::vector<float>, std::vector<std::int16_t>, std::vector<std::uint16_t>,
                 std::vector<std::uint8_t>, std::vector<std::int8_t>>;

const char* voxel_type_name(VoxelType type);

class Volume {
 public:
  Volume() = default;
  // Float voxels, all zero.
  Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction);
  // Geometry for voxels already read into `voxels` (size[0] * size[1] * size[2] of them).
  Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction, VoxelBuffer&& voxels);

  const std::array<int, 3>& size() const { return size_; }
  const Vec3& spacing() const { return spacing_; }
  const Vec3& origin() const { return origin_; }
  const Mat3& direction() const { return direction_; }
  std::size_t voxel_count() const {
    return std::visit([](const auto& v) { return v.size(); }, voxels_);
  }
  VoxelType voxel_type() const { return static_cast<VoxelType>(voxels_.index()); }
  // Memory held by the voxels.
  std::size_t bytes() const {
    return std::visit([](const auto& v) { return v.size() * sizeof(v[0]); }, voxels_);
  }

  // Voxel values converted to float, whatever the stored type.
  float value(std::size_t offset) const {
    return std::visit([offset](const auto& v) { return static_cast<float>(v[offset]); }, voxels_);
  }
  float at(int i, int j, int k) const { return value(offset(i, j, k)); }
  // The min and max voxel values (0, 0 for an empty volume).
  std::pair<float, float> value_range() const;

  // The stored voxels, for code that works in their own type (the sampler, the writers).
  const VoxelBuffer& voxels() const { return voxels_; }
  // Float voxels only (phantoms, tests): throws std::logic_error for any other voxel type,
  // so code that assumed float fails loudly instead of misreading integers.
  std::vector<float>& data();
  const std::vector<float>& data() const;

  // Continuous index <-> world (mm). Index (0,0,0) is the centre of the first voxel.
  Vec3 index_to_world(const Vec3& index) const;
  Vec3 world_to_index(const Vec3& world) const;
  // True when the continuous index lies within `margin` voxels inside the sampled grid.
  bool contains_index(const Vec3& index, double margin = 0.0) const;
  // How far inside the box of voxel centres a point lies (mm, along the grid axes, to its
  // nearest face); negative outside.
  double distance_inside_grid_mm(const Vec3& world) const;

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
  VoxelBuffer voxels_;
};

// One voxel value stored as To: exact into float; into an integer type rounded to the nearest,
// saturated to the type's range, NaN as 0 (a scanner's rounding).
template <typename To, typename From>
To convert_voxel(From x) {
  if constexpr (std::is_floating_point_v<To>) {
    return static_cast<To>(x);
  } else {
    const double r = std::round(static_cast<double>(x));
    const double lo = std::numeric_limits<To>::lowest(), hi = std::numeric_limits<To>::max();
    return std::isnan(r) ? To{0} : static_cast<To>(std::clamp(r, lo, hi));
  }
}

// `count` zero voxels of `type` (on huge pages where the kernel offers them).
VoxelBuffer make_voxel_buffer(VoxelType type, std::size_t count);

// The same volume with its voxels stored as `type`: integer types take the nearest integer,
// saturated to the type's range, NaN as 0 (a scanner's rounding); float is exact from all.
Volume convert_voxels(const Volume& v, VoxelType type);

// Throws InvalidInput (naming `source`) unless spacing is finite and positive, the direction
// matrix is orthonormal, the origin is finite and every voxel is finite (float voxels; an
// integer cannot be anything else).
void validate_volume(const Volume& v, const std::string& source);

}  // namespace refine
