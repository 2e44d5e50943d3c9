#pragma once
// Shared by the per-format header checks (header_check_nrrd/nifti/metaimage.cpp): file
// access, number parsing, voxel-count and data-size checks.
#include <cstdint>
#include <string>
#include <vector>

namespace refine::header_check_detail {

constexpr std::size_t kMaxHeaderBytes = 1 << 20;

bool ends_with(const std::string& s, const std::string& suffix);
std::string trim(const std::string& s);
std::string lower(std::string s);
[[noreturn]] void fail(const std::string& path, const std::string& what);
std::uintmax_t file_size_of(const std::string& path);
std::vector<double> parse_numbers(const std::string& path, const std::string& field,
                                  const std::string& text);
std::uint64_t checked_voxel_count(const std::string& path, const std::vector<double>& sizes,
                                  std::uint64_t max_voxels);
std::uint64_t inflated_size(const std::string& path, std::uint64_t offset, std::uint64_t wanted);
void require_data(const std::string& path, std::uint64_t available, std::uint64_t needed);
void require_raw_data(const std::string& path, const std::string& data_path, std::uint64_t offset,
                      std::uint64_t needed);

void check_nrrd(const std::string& path, std::uint64_t max_voxels);
void check_nifti(const std::string& path, std::uint64_t max_voxels);
void check_metaimage(const std::string& path, std::uint64_t max_voxels);

}  // namespace refine::header_check_detail
