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
#include "refine/core/inflate_stream.h"
#include "refine/core/input_file.h"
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

std::string data_file_path(const std::string& header, const std::string& name, bool anywhere) {
  fs::path dir = fs::path(header).parent_path();
  const fs::path data = fs::path(name).is_absolute() || dir.empty() ? fs::path(name) : dir / name;
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::exists(data, ec)) fail(header, "data file '" + data.string() + "' does not exist");
  const std::string kind = non_regular_kind(data.string());
  if (!kind.empty())
    fail(header, "data file '" + data.string() + "' is " + kind + ", not a regular file");
  if (!anywhere) {
    // Symbolic links and '..' resolved: the data must lie in the header's directory tree.
    std::error_code ec_dir, ec_data;
    const fs::path root = fs::canonical(dir, ec_dir), real = fs::canonical(data, ec_data);
    if (ec_dir || ec_data)
      throw IoError(header + ": cannot resolve data file '" + data.string() + "'");
    const auto mismatch = std::mismatch(root.begin(), root.end(), real.begin(), real.end());
    if (mismatch.first != root.end())
      fail(header, "data file '" + data.string() + "' lies outside the header's directory (" +
                       root.string() + "); refused unless --allow-data-file-anywhere is given");
  }
  return data.string();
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

// Decompresses (gzip or zlib) from `offset` and returns how many bytes it yields (and how
// many compressed bytes it spans); the stream must be intact (zlib checks its CRC) and end
// with its end marker, and may yield at most kInflateSlack bytes more than `wanted`, so a
// stream that expands to gigabytes costs no more than the header's size. Output goes through
// a fixed buffer to `sink` (its first `wanted` bytes); nothing is kept.
Inflated inflated_size(const std::string& path, const std::string& data_path, std::uint64_t offset,
                       std::uint64_t wanted, const ByteSink& sink) {
  const std::string where = data_path == path ? std::string() : "data file '" + data_path + "': ";
  std::ifstream in(data_path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open " + where + "for reading");
  in.seekg(static_cast<std::streamoff>(offset));
  InflateStream zs(15 + 32);
  if (!zs.ok) throw IoError(path + ": zlib init failed");
  std::vector<unsigned char> inbuf(1 << 16), outbuf(1 << 18);
  std::uint64_t read = 0;
  auto refill = [&] {
    if (zs.avail_in == 0 && in) {
      in.read(reinterpret_cast<char*>(inbuf.data()), static_cast<std::streamsize>(inbuf.size()));
      zs.next_in = inbuf.data();
      zs.avail_in = static_cast<uInt>(in.gcount());
      read += zs.avail_in;
    }
    return zs.avail_in > 0;
  };
  auto stop = [&](const std::string& what) { fail(path, where + what); };
  std::uint64_t produced = 0;
  bool ended = false;
  while (refill()) {
    zs.next_out = outbuf.data();
    zs.avail_out = static_cast<uInt>(outbuf.size());
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const std::size_t got = outbuf.size() - zs.avail_out;
    if (sink && produced < wanted)
      sink(outbuf.data(),
           static_cast<std::size_t>(std::min<std::uint64_t>(got, wanted - produced)));
    produced += got;
    if (produced > wanted + kInflateSlack) {
      std::ostringstream m;
      m << "compressed data expands beyond the " << wanted << " bytes the header declares";
      stop(m.str());
    }
    if (ret == Z_STREAM_END) {
      // Another gzip member may follow; other trailing bytes are ignored, as gzread does.
      if (!refill() || zs.next_in[0] != 0x1f) {
        ended = true;
        break;
      }
      inflateReset(&zs);
    } else if (ret != Z_OK && !(ret == Z_BUF_ERROR && zs.avail_in == 0)) {
      stop("compressed data is corrupt (" + std::string(zs.msg ? zs.msg : "zlib error") + ")");
    }
  }
  if (!ended) {
    std::ostringstream m;
    m << "compressed data is truncated: the stream breaks off without its end marker after "
      << produced << " bytes (the header needs " << wanted << ")";
    stop(m.str());
  }
  return {produced, read - zs.avail_in};
}

void scan_raw(const std::string& path, const std::string& data_path, std::uint64_t offset,
              std::uint64_t length, const ByteSink& sink) {
  std::ifstream in(data_path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open " + data_path + " for reading");
  in.seekg(static_cast<std::streamoff>(offset));
  std::vector<unsigned char> buf(1 << 18);
  while (length > 0 && in) {
    in.read(reinterpret_cast<char*>(buf.data()),
            static_cast<std::streamsize>(std::min<std::uint64_t>(buf.size(), length)));
    const auto got = static_cast<std::size_t>(in.gcount());
    sink(buf.data(), got);
    length -= got;
  }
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
