#pragma once
// Shared by the per-format header checks (header_check_nrrd/nifti/metaimage.cpp): file
// access, number parsing, voxel-count and data-size checks.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "refine/volume/nrrd_ascii.h"
#include "refine/volume/volume_io.h"

namespace refine::header_check_detail {

constexpr std::size_t kMaxHeaderBytes = 1 << 20;
// How much more a compressed stream may yield than its header declares (trailing padding).
constexpr std::uint64_t kInflateSlack = 1 << 20;

bool ends_with(const std::string& s, const std::string& suffix);
std::string trim(const std::string& s);
std::string lower(std::string s);
[[noreturn]] void fail(const std::string& path, const std::string& what);
std::uintmax_t file_size_of(const std::string& path);
std::vector<double> parse_numbers(const std::string& path, const std::string& field,
                                  const std::string& text);
std::uint64_t checked_voxel_count(const std::string& path, const std::vector<double>& sizes,
                                  std::uint64_t max_voxels);
// The path of a detached data file `name` given in `header`: a regular file, in the header's
// directory or below it unless `anywhere`. Throws InvalidInput naming both.
std::string data_file_path(const std::string& header, const std::string& name, bool anywhere);
struct Inflated {
  std::uint64_t bytes = 0, compressed = 0;
};
// Receives data bytes in file order.
using ByteSink = std::function<void(const unsigned char* data, std::size_t n)>;
Inflated inflated_size(const std::string& path, const std::string& data_path, std::uint64_t offset,
                       std::uint64_t wanted, const ByteSink& sink = {});
// Feeds `length` bytes of `data_path` from `offset` to `sink` (fewer if the file is shorter).
void scan_raw(const std::string& path, const std::string& data_path, std::uint64_t offset,
              std::uint64_t length, const ByteSink& sink);
void require_data(const std::string& path, std::uint64_t available, std::uint64_t needed);
void require_raw_data(const std::string& path, const std::string& data_path, std::uint64_t offset,
                      std::uint64_t needed);

// ASCII NRRD voxels are returned for read_nrrd_ascii; every other check returns nothing.
std::optional<NrrdAsciiData> check_nrrd(const std::string& path, const VolumeReadOptions& options);
void check_nifti(const std::string& path, const VolumeReadOptions& options);
void check_metaimage(const std::string& path, const VolumeReadOptions& options);

}  // namespace refine::header_check_detail
