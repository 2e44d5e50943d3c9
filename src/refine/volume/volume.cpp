#include "refine/volume/volume.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "refine/core/errors.h"

namespace refine {

Volume::Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction)
    : size_(size), spacing_(spacing), origin_(origin), direction_(direction) {
  data_.assign(static_cast<std::size_t>(size[0]) * size[1] * size[2], 0.0f);
}

Volume::Volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin, Mat3 direction,
               std::vector<float>&& voxels)
    : size_(size),
      spacing_(spacing),
      origin_(origin),
      direction_(direction),
      data_(std::move(voxels)) {
  if (data_.size() != static_cast<std::size_t>(size[0]) * size[1] * size[2])
    throw NumericalError("volume: voxel buffer does not match the size");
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

double Volume::min_spacing() const {
  return std::min({spacing_.x, spacing_.y, spacing_.z});
}
double Volume::max_spacing() const {
  return std::max({spacing_.x, spacing_.y, spacing_.z});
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
