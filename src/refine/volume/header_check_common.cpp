// Helpers of the header checks.
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "refine/core/errors.h"
#include "refine/volume/header_check_detail.h"

namespace fs = std::filesystem;

namespace refine::header_check_detail {

bool ends_with(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  return std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                    [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InvalidInput(path + ": " + what);
}

std::uintmax_t file_size_of(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read: " + ec.message());
  return n;
}

// Parses whitespace-separated numbers; any token that is not a number is an error.
std::vector<double> parse_numbers(const std::string& path, const std::string& field,
                                  const std::string& text) {
  std::vector<double> out;
  std::string cleaned = text;
  for (char& c : cleaned)
    if (c == '(' || c == ')' || c == ',') c = ' ';
  std::istringstream in(cleaned);
  std::string tok;
  while (in >> tok) {
    const std::string l = lower(tok);
    if (l == "nan" || l == "-nan" || l == "inf" || l == "-inf" || l == "+inf")
      fail(path, "field '" + field + "' has a non-finite value '" + tok + "'");
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      fail(path, "field '" + field + "' has '" + tok + "' where a number was expected");
    if (!std::isfinite(v)) fail(path, "field '" + field + "' has a non-finite value");
    out.push_back(v);
  }
  return out;
}

std::uint64_t checked_voxel_count(const std::string& path, const std::vector<double>& sizes,
                                  std::uint64_t max_voxels) {
  long double count = 1;
  for (double s : sizes) {
    if (s < 1 || s != std::floor(s) || s > 1e9) {
      std::ostringstream m;
      m << "image size " << s << " is not a positive integer";
      fail(path, m.str());
    }
    count *= s;
  }
  if (count > static_cast<long double>(max_voxels)) {
    std::ostringstream m;
    m << "header claims " << static_cast<double>(count) << " voxels, more than the cap of "
      << max_voxels << " (raise it with --max-voxels if the volume is real)";
    fail(path, m.str());
  }
  return static_cast<std::uint64_t>(count);
}

// Decompresses (gzip or zlib) from `offset` and returns how many bytes it yields, stopping
// once `wanted` is reached so that a huge stream costs no more than needed.
std::uint64_t inflated_size(const std::string& path, std::uint64_t offset, std::uint64_t wanted) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open");
  in.seekg(static_cast<std::streamoff>(offset));
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw IoError(path + ": zlib init failed");
  std::vector<unsigned char> inbuf(1 << 16), outbuf(1 << 18);
  std::uint64_t produced = 0;
  int ret = Z_OK;
  while (produced < wanted && ret != Z_STREAM_END) {
    in.read(reinterpret_cast<char*>(inbuf.data()), static_cast<std::streamsize>(inbuf.size()));
    const auto got = in.gcount();
    if (got <= 0) break;
    zs.next_in = inbuf.data();
    zs.avail_in = static_cast<uInt>(got);
    while (zs.avail_in > 0 && produced < wanted) {
      zs.next_out = outbuf.data();
      zs.avail_out = static_cast<uInt>(outbuf.size());
      ret = inflate(&zs, Z_NO_FLUSH);
      if (ret == Z_STREAM_END) {
        produced += outbuf.size() - zs.avail_out;
        if (zs.avail_in > 0) inflateReset(&zs);  // concatenated gzip members
        ret = Z_OK;
        continue;
      }
      if (ret != Z_OK && ret != Z_BUF_ERROR) {
        inflateEnd(&zs);
        fail(path, "compressed data is corrupt");
      }
      produced += outbuf.size() - zs.avail_out;
      if (ret == Z_BUF_ERROR) break;
    }
  }
  inflateEnd(&zs);
  return produced;
}

void require_data(const std::string& path, std::uint64_t available, std::uint64_t needed) {
  if (available < needed) {
    std::ostringstream m;
    m << "data is truncated: the header needs " << needed << " bytes of voxels, the file holds "
      << available;
    fail(path, m.str());
  }
}

// The uncompressed data from `offset` in `data_path` must hold `needed` bytes.
void require_raw_data(const std::string& path, const std::string& data_path, std::uint64_t offset,
                      std::uint64_t needed) {
  const std::uintmax_t total = file_size_of(data_path);
  require_data(path, total > offset ? total - offset : 0, needed);
}

}  // namespace refine::header_check_detail
