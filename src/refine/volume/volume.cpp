#include "refine/volume/volume.h"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "refine/core/errors.h"

namespace refine {

Volume::Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction)
    : size_(size), spacing_(spacing), origin_(origin), direction_(direction) {
  voxels_ =
      make_voxel_buffer(VoxelType::Float32, static_cast<std::size_t>(size[0]) * size[1] * size[2]);
}

Volume::Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction,
               VoxelBuffer&& voxels)
    : size_(size),
      spacing_(spacing),
      origin_(origin),
      direction_(direction),
      voxels_(std::move(voxels)) {
  if (voxel_count() != static_cast<std::size_t>(size[0]) * size[1] * size[2])
    throw NumericalError("volume: voxel buffer does not match the size");
}

const char* voxel_type_name(VoxelType type) {
  switch (type) {
    case VoxelType::Float32:
      return "float32";
    case VoxelType::Int16:
      return "int16";
    case VoxelType::UInt16:
      return "uint16";
    case VoxelType::UInt8:
      return "uint8";
    case VoxelType::Int8:
      return "int8";
  }
  return "unknown";
}

std::vector<float>& Volume::data() {
  if (auto* floats = std::get_if<std::vector<float>>(&voxels_)) return *floats;
  throw std::logic_error(std::string("Volume::data() on ") + voxel_type_name(voxel_type()) +
                         " voxels; it holds float voxels only");
}

const std::vector<float>& Volume::data() const {
  return const_cast<Volume*>(this)->data();
}

std::pair<float, float> Volume::value_range() const {
  return std::visit(
      [](const auto& v) -> std::pair<float, float> {
        if (v.empty()) return {0.0f, 0.0f};
        // The select form compiles to vector min/max (std::minmax_element does not); the
        // range in the stored type converts exactly.
        auto lo = v[0], hi = lo;
        for (const auto x : v) {
          lo = x < lo ? x : lo;
          hi = x > hi ? x : hi;
        }
        return {static_cast<float>(lo), static_cast<float>(hi)};
      },
      voxels_);
}

Vec3 Volume::index_to_world(const Vec3& index) const {
  const Vec3 scaled{index.x * spacing_.x, index.y * spacing_.y, index.z * spacing_.z};
  return origin_ + mul(direction_, scaled);
}

Vec3 Volume::world_to_index(const Vec3& world) const {
  // The direction matrix is orthonormal (validated), so its inverse is its transpose.
  const Vec3 local = mul_transposed(direction_, world - origin_);
  return {local.x / spacing_.x, local.y / spacing_.y, local.z / spacing_.z};
}

bool Volume::contains_index(const Vec3& index, double margin) const {
  for (int a = 0; a < 3; ++a)
    if (index[a] < margin || index[a] > size_[a] - 1 - margin) return false;
  return true;
}

double Volume::distance_inside_grid_mm(const Vec3& world) const {
  const Vec3 index = world_to_index(world);
  double d = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
    d = std::min({d, index[a] * spacing_[a], (size_[a] - 1 - index[a]) * spacing_[a]});
  return d;
}

double Volume::min_spacing() const {
  return std::min({spacing_.x, spacing_.y, spacing_.z});
}
double Volume::max_spacing() const {
  return std::max({spacing_.x, spacing_.y, spacing_.z});
}

namespace {

// Backed by transparent huge pages where the kernel offers them: a 512^3 float volume is
// 131072 page faults with 4 KB pages, about a second on this machine.
template <typename Voxel>
std::vector<Voxel> zero_voxels(std::size_t count) {
  std::vector<Voxel> voxels;
  voxels.reserve(count);
  const std::uintptr_t huge = 2u << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(voxels.data()) + huge - 1) & ~(huge - 1);
  const auto end = reinterpret_cast<std::uintptr_t>(voxels.data() + count) & ~(huge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  voxels.resize(count);
  return voxels;
}

}  // namespace

VoxelBuffer make_voxel_buffer(VoxelType type, std::size_t count) {
  switch (type) {
    case VoxelType::Int16:
      return zero_voxels<std::int16_t>(count);
    case VoxelType::UInt16:
      return zero_voxels<std::uint16_t>(count);
    case VoxelType::UInt8:
      return zero_voxels<std::uint8_t>(count);
    case VoxelType::Int8:
      return zero_voxels<std::int8_t>(count);
    case VoxelType::Float32:
      break;
  }
  return zero_voxels<float>(count);
}

Volume convert_voxels(const Volume& v, VoxelType type) {
  VoxelBuffer out = make_voxel_buffer(type, v.voxel_count());
  std::visit(
      [&v](auto& to) {
        using To = typename std::decay_t<decltype(to)>::value_type;
        std::visit(
            [&to](const auto& from) {
              for (std::size_t i = 0; i < from.size(); ++i) to[i] = convert_voxel<To>(from[i]);
            },
            v.voxels());
      },
      out);
  return Volume(v.size(), v.spacing(), v.origin(), v.direction(), std::move(out));
}

void validate_volume(const Volume& v, const std::string& source) {
  for (int a = 0; a < 3; ++a) {
    if (v.size()[a] < 2) {
      std::ostringstream m;
      m << source << ": size along axis " << a << " is " << v.size()[a]
        << "; a 3D volume needs at least 2 voxels on every axis";
      throw InvalidInput(m.str());
    }
    if (!std::isfinite(v.spacing()[a]) || v.spacing()[a] <= 0) {
      std::ostringstream m;
      m << source << ": spacing along axis " << a << " is " << v.spacing()[a]
        << "; it must be finite and > 0";
      throw InvalidInput(m.str());
    }
  }
  if (!is_finite(v.origin())) throw InvalidInput(source + ": origin is not finite");
  const Mat3& d = v.direction();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += d[k][r] * d[k][c];
      const double expected = r == c ? 1.0 : 0.0;
      if (!std::isfinite(s) || std::abs(s - expected) > 1e-4) {
        throw InvalidInput(source + ": direction matrix is not orthonormal");
      }
    }
  if (v.voxel_type() != VoxelType::Float32) return;
  const auto& data = v.data();
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (!std::isfinite(data[i])) {
      const std::size_t nx = v.size()[0], ny = v.size()[1];
      std::ostringstream m;
      m << source << ": voxel (" << i % nx << ", " << (i / nx) % ny << ", " << i / (nx * ny)
        << ") is " << data[i] << "; all voxels must be finite";
      throw InvalidInput(m.str());
    }
  }
}

}  // namespace refine
