// NIfTI-1 (.nii, .nii.gz) header check.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/volume/header_check_detail.h"

namespace refine::header_check_detail {

template <typename T>
T read_le(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

namespace {

// nifti1_io (inside ITK) silently replaces NaN and infinite float voxels with 0, so
// refine-mesh looks at them first: fed the data bytes in order (`skip` bytes of header
// first), it refuses the first non-finite voxel.
class NonFiniteScan {
 public:
  NonFiniteScan(const std::string& path, std::uint64_t skip, int bytes, bool swap,
                std::array<int, 3> dims)
      : path_(path), skip_(skip), bytes_(bytes), swap_(swap), dims_(dims) {}
  void feed(const unsigned char* data, std::size_t n) {
    std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(skip_, n));
    skip_ -= k;
    while (k < n) {
      if (filled_ == 0 && n - k >= static_cast<std::size_t>(bytes_)) {
        check(data + k);
        k += bytes_;
        continue;
      }
      element_[filled_++] = data[k++];
      if (filled_ == bytes_) {
        filled_ = 0;
        check(element_);
      }
    }
  }

 private:
  void check(const unsigned char* e) {
    const double v = bytes_ == 4 ? read_le<float>(e, swap_) : read_le<double>(e, swap_);
    if (!std::isfinite(v)) {
      const std::uint64_t i = index_, nx = dims_[0], ny = dims_[1];
      std::ostringstream m;
      m << "voxel (" << i % nx << ", " << (i / nx) % ny << ", " << i / (nx * ny) << ") is " << v
        << "; all voxels must be finite";
      fail(path_, m.str());
    }
    ++index_;
  }
  const std::string& path_;
  std::uint64_t skip_;
  int bytes_;
  bool swap_;
  std::array<int, 3> dims_;
  unsigned char element_[8] = {};
  int filled_ = 0;
  std::uint64_t index_ = 0;
};

}  // namespace

void check_nifti(const std::string& path, const VolumeReadOptions& options) {
  const bool gz = ends_with(path, ".gz");
  std::array<unsigned char, 348> h{};
  if (gz) {
    gzFile f = gzopen(path.c_str(), "rb");
    if (!f) throw IoError(path + ": cannot open for reading");
    const int got = gzread(f, h.data(), static_cast<unsigned>(h.size()));
    gzclose(f);
    if (got != static_cast<int>(h.size())) fail(path, "too short for a NIfTI-1 header");
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(path + ": cannot open for reading");
    in.read(reinterpret_cast<char*>(h.data()), static_cast<std::streamsize>(h.size()));
    if (in.gcount() != static_cast<std::streamsize>(h.size()))
      fail(path, "too short for a NIfTI-1 header");
  }
  const int sizeof_hdr = read_le<std::int32_t>(&h[0], false);
  bool swap = false;
  if (sizeof_hdr != 348) {
    if (read_le<std::int32_t>(&h[0], true) == 348) {
      swap = true;
    } else if (sizeof_hdr == 540 || read_le<std::int32_t>(&h[0], true) == 540) {
      fail(path, "NIfTI-2 is not supported; save as NIfTI-1, NRRD or MetaImage");
    } else {
      fail(path, "not a NIfTI-1 file (sizeof_hdr is not 348)");
    }
  }
  if (std::memcmp(&h[344], "n+1", 4) != 0 && std::memcmp(&h[344], "ni1", 4) != 0)
    fail(path, "not a NIfTI-1 file (bad magic)");
  if (std::memcmp(&h[344], "ni1", 4) == 0)
    fail(path, "two-file NIfTI (.hdr/.img) is not supported; use a single .nii");
  std::array<int, 8> dim{};
  for (int i = 0; i < 8; ++i) dim[i] = read_le<std::int16_t>(&h[40 + 2 * i], swap);
  if (dim[0] < 3 || dim[0] > 7) {
    std::ostringstream m;
    m << "has " << dim[0] << " dimensions; refine-mesh needs a 3D scalar volume";
    fail(path, m.str());
  }
  for (int i = 4; i <= dim[0]; ++i)
    if (dim[i] > 1) {
      std::ostringstream m;
      m << "dimension " << i << " has size " << dim[i]
        << "; refine-mesh needs a 3D scalar volume (no time or component axis)";
      fail(path, m.str());
    }
  const std::uint64_t voxels = checked_voxel_count(
      path, {double(dim[1]), double(dim[2]), double(dim[3])}, options.max_voxels);
  const int datatype = read_le<std::int16_t>(&h[70], swap);
  static const std::map<int, int> bytes_of = {{2, 1},   {4, 2},   {8, 4},   {16, 4},   {64, 8},
                                              {256, 1}, {512, 2}, {768, 4}, {1024, 8}, {1280, 8}};
  const auto bt = bytes_of.find(datatype);
  if (bt == bytes_of.end()) {
    std::ostringstream m;
    m << "datatype " << datatype << " is not a real scalar type (RGB/complex are not read)";
    fail(path, m.str());
  }
  for (int i = 1; i <= 3; ++i) {
    const float p = read_le<float>(&h[76 + 4 * i], swap);
    if (!std::isfinite(p) || p <= 0) {
      std::ostringstream m;
      m << "pixdim[" << i << "] (voxel spacing) is " << p << "; it must be finite and > 0";
      fail(path, m.str());
    }
  }
  const int qform_code = read_le<std::int16_t>(&h[252], swap);
  const int sform_code = read_le<std::int16_t>(&h[254], swap);
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(read_le<float>(&h[256 + 4 * i], swap)) && qform_code > 0)
      fail(path, "qform (quatern/qoffset) has a non-finite value");
  for (int i = 0; i < 12; ++i)
    if (!std::isfinite(read_le<float>(&h[280 + 4 * i], swap)))
      fail(path, sform_code > 0 ? "sform (srow_x/y/z) has a non-finite value"
                                : "unused sform (srow_x/y/z) has a non-finite value");
  const float vox_offset = read_le<float>(&h[108], swap);
  if (!std::isfinite(vox_offset) || vox_offset < 0 || vox_offset > 0x1p40f)
    fail(path, "vox_offset is invalid");
  // nifti1_io treats a non-finite scl_slope as "no scaling" and ITK then applies the rest: a
  // NaN or infinite slope or intercept is a corrupt header, not unscaled data.
  for (const auto& [at, name] : {std::pair{112, "scl_slope"}, std::pair{116, "scl_inter"}}) {
    const float v = read_le<float>(&h[at], swap);
    if (!std::isfinite(v)) {
      std::ostringstream m;
      m << name << " (intensity scaling) is " << v << "; it must be finite";
      fail(path, m.str());
    }
  }
  const std::uint64_t offset = static_cast<std::uint64_t>(vox_offset);
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(bt->second);
  const bool floating = datatype == 16 || datatype == 64;
  NonFiniteScan scan(path, gz ? offset : 0, bt->second, swap, {dim[1], dim[2], dim[3]});
  const ByteSink sink = [&scan](const unsigned char* d, std::size_t n) { scan.feed(d, n); };
  if (gz) {
    const std::uint64_t total =
        inflated_size(path, path, 0, offset + needed, floating ? sink : ByteSink{}).bytes;
    require_data(path, total > offset ? total - offset : 0, needed);
  } else {
    require_raw_data(path, path, offset, needed);
    if (floating) scan_raw(path, path, offset, needed, sink);
  }
}

}  // namespace refine::header_check_detail
