#include "refine/volume/header_check.h"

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

namespace fs = std::filesystem;

namespace refine {
namespace {

constexpr std::size_t kMaxHeaderBytes = 1 << 20;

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

int nrrd_type_bytes(const std::string& t) {
  static const std::map<std::string, int> types = {{"signed char", 1},
                                                   {"int8", 1},
                                                   {"int8_t", 1},
                                                   {"uchar", 1},
                                                   {"unsigned char", 1},
                                                   {"uint8", 1},
                                                   {"uint8_t", 1},
                                                   {"short", 2},
                                                   {"short int", 2},
                                                   {"signed short", 2},
                                                   {"signed short int", 2},
                                                   {"int16", 2},
                                                   {"int16_t", 2},
                                                   {"ushort", 2},
                                                   {"unsigned short", 2},
                                                   {"unsigned short int", 2},
                                                   {"uint16", 2},
                                                   {"uint16_t", 2},
                                                   {"int", 4},
                                                   {"signed int", 4},
                                                   {"int32", 4},
                                                   {"int32_t", 4},
                                                   {"uint", 4},
                                                   {"unsigned int", 4},
                                                   {"uint32", 4},
                                                   {"uint32_t", 4},
                                                   {"longlong", 8},
                                                   {"long long", 8},
                                                   {"long long int", 8},
                                                   {"signed long long", 8},
                                                   {"signed long long int", 8},
                                                   {"int64", 8},
                                                   {"int64_t", 8},
                                                   {"ulonglong", 8},
                                                   {"unsigned long long", 8},
                                                   {"unsigned long long int", 8},
                                                   {"uint64", 8},
                                                   {"uint64_t", 8},
                                                   {"float", 4},
                                                   {"double", 8}};
  const auto it = types.find(lower(t));
  return it == types.end() ? 0 : it->second;
}

void check_nrrd(const std::string& path, std::uint64_t max_voxels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::string line;
  if (!std::getline(in, line) || line.rfind("NRRD000", 0) != 0)
    fail(path, "not a NRRD file (first line must be NRRD000x)");
  std::map<std::string, std::string> fields;
  std::size_t consumed = line.size() + 1;
  bool ended = false;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) fail(path, "header is longer than 1 MB; not a NRRD header");
    const std::string t = trim(line);
    if (t.empty()) {
      ended = true;
      break;
    }
    if (t[0] == '#') continue;
    const auto colon = t.find(": ");
    const auto keyval = t.find(":=");
    if (keyval != std::string::npos && (colon == std::string::npos || keyval < colon))
      continue;  // key/value pairs carry metadata only
    if (colon == std::string::npos) fail(path, "malformed header line '" + t + "'");
    fields[lower(trim(t.substr(0, colon)))] = trim(t.substr(colon + 2));
  }
  auto get = [&](const std::string& key) -> std::string {
    const auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
  };
  if (get("dimension").empty()) fail(path, "header has no 'dimension' field");
  const auto dim = parse_numbers(path, "dimension", get("dimension"));
  if (dim.size() != 1) fail(path, "field 'dimension' must be one integer");
  if (dim[0] != 3) {
    std::ostringstream m;
    m << "has dimension " << dim[0]
      << "; refine-mesh needs a 3D scalar volume (no component or time axis)";
    fail(path, m.str());
  }
  const auto sizes = parse_numbers(path, "sizes", get("sizes"));
  if (sizes.size() != 3) fail(path, "field 'sizes' must list 3 sizes");
  const std::uint64_t voxels = checked_voxel_count(path, sizes, max_voxels);
  const std::string type = get("type");
  const int bytes = nrrd_type_bytes(type);
  if (bytes == 0) fail(path, "field 'type' is '" + type + "', not a scalar type refine-mesh reads");
  for (const char* key : {"spacings", "space origin", "space directions", "thicknesses"}) {
    std::string v = get(key);
    std::string no_none;
    std::istringstream words(v);
    std::string w;
    while (words >> w)
      if (lower(w) != "none") no_none += w + " ";
    if (!v.empty()) parse_numbers(path, key, no_none);
  }
  const std::string encoding = lower(get("encoding"));
  std::string data_file = get("data file");
  if (data_file.empty()) data_file = get("datafile");
  std::string data_path = path;
  std::uint64_t offset = 0;
  if (!data_file.empty()) {
    if (data_file.find('%') != std::string::npos || lower(data_file).rfind("list", 0) == 0)
      fail(path, "multi-file NRRD data ('" + data_file + "') is not supported");
    data_path = (fs::path(path).parent_path() / data_file).string();
    if (!fs::exists(data_path)) fail(path, "data file '" + data_path + "' does not exist");
  } else {
    if (!ended) fail(path, "header does not end with a blank line and names no data file");
    offset = consumed;
  }
  const std::string skip = get("byte skip");
  if (!skip.empty() && skip != "-1") {
    const auto s = parse_numbers(path, "byte skip", skip);
    if (s.size() == 1 && s[0] > 0) offset += static_cast<std::uint64_t>(s[0]);
  }
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(bytes);
  if (encoding == "raw") {
    require_raw_data(path, data_path, offset, needed);
  } else if (encoding == "gzip" || encoding == "gz") {
    require_data(path, inflated_size(data_path, offset, needed), needed);
  } else if (encoding != "ascii" && encoding != "text" && encoding != "txt") {
    fail(path, "encoding '" + encoding + "' is not supported (use raw, gzip or ascii)");
  }
}

template <typename T>
T read_le(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

void check_nifti(const std::string& path, std::uint64_t max_voxels) {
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
  const std::uint64_t voxels =
      checked_voxel_count(path, {double(dim[1]), double(dim[2]), double(dim[3])}, max_voxels);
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
  if (!std::isfinite(vox_offset) || vox_offset < 0) fail(path, "vox_offset is invalid");
  const std::uint64_t offset = static_cast<std::uint64_t>(vox_offset);
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(bt->second);
  if (gz) {
    const std::uint64_t total = inflated_size(path, 0, offset + needed);
    require_data(path, total > offset ? total - offset : 0, needed);
  } else {
    require_raw_data(path, path, offset, needed);
  }
}

void check_metaimage(const std::string& path, std::uint64_t max_voxels) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open for reading");
  std::map<std::string, std::string> fields;
  std::string line;
  std::size_t consumed = 0;
  bool have_data_file = false;
  while (std::getline(in, line)) {
    consumed += line.size() + 1;
    if (consumed > kMaxHeaderBytes) fail(path, "header is longer than 1 MB; not a MetaImage");
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      if (trim(line).empty()) continue;
      fail(path, "malformed header line '" + trim(line) + "'");
    }
    const std::string key = lower(trim(line.substr(0, eq)));
    fields[key] = trim(line.substr(eq + 1));
    if (key == "elementdatafile") {
      have_data_file = true;
      break;
    }
  }
  if (!have_data_file) fail(path, "header has no ElementDataFile field");
  auto get = [&](const std::string& key) -> std::string {
    const auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
  };
  const auto ndims = parse_numbers(path, "NDims", get("ndims"));
  if (ndims.size() != 1) fail(path, "field 'NDims' must be one integer");
  if (ndims[0] != 3) {
    std::ostringstream m;
    m << "NDims is " << ndims[0] << "; refine-mesh needs a 3D scalar volume";
    fail(path, m.str());
  }
  const auto sizes = parse_numbers(path, "DimSize", get("dimsize"));
  if (sizes.size() != 3) fail(path, "field 'DimSize' must list 3 sizes");
  const std::uint64_t voxels = checked_voxel_count(path, sizes, max_voxels);
  const std::string channels = get("elementnumberofchannels");
  if (!channels.empty()) {
    const auto c = parse_numbers(path, "ElementNumberOfChannels", channels);
    if (c.size() != 1 || c[0] != 1)
      fail(path, "has " + channels + " components per voxel; refine-mesh needs a scalar volume");
  }
  static const std::map<std::string, int> bytes_of = {
      {"met_char", 1},      {"met_uchar", 1},      {"met_short", 2}, {"met_ushort", 2},
      {"met_int", 4},       {"met_uint", 4},       {"met_long", 4},  {"met_ulong", 4},
      {"met_long_long", 8}, {"met_ulong_long", 8}, {"met_float", 4}, {"met_double", 8}};
  const auto bt = bytes_of.find(lower(get("elementtype")));
  if (bt == bytes_of.end())
    fail(path, "ElementType '" + get("elementtype") + "' is not a scalar type refine-mesh reads");
  for (const char* key : {"elementspacing", "elementsize"}) {
    const std::string v = get(key);
    if (v.empty()) continue;
    const auto s = parse_numbers(path, key, v);
    if (s.size() != 3) fail(path, std::string("field '") + key + "' must list 3 values");
    for (double x : s)
      if (x <= 0) fail(path, std::string("field '") + key + "' has a spacing <= 0");
  }
  for (const char* key : {"offset", "position", "origin", "transformmatrix", "rotation",
                          "orientation", "centerofrotation"}) {
    const std::string v = get(key);
    if (!v.empty()) parse_numbers(path, key, v);
  }
  const std::string data_file = get("elementdatafile");
  const bool compressed = lower(get("compresseddata")) == "true";
  std::string data_path = path;
  std::uint64_t offset = consumed;
  if (lower(data_file) != "local") {
    if (lower(data_file).rfind("list", 0) == 0 || data_file.find('%') != std::string::npos)
      fail(path, "multi-file MetaImage data ('" + data_file + "') is not supported");
    data_path = (fs::path(path).parent_path() / data_file).string();
    if (!fs::exists(data_path)) fail(path, "data file '" + data_path + "' does not exist");
    offset = 0;
  }
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(bt->second);
  if (compressed) {
    require_data(path, inflated_size(data_path, offset, needed), needed);
  } else {
    require_raw_data(path, data_path, offset, needed);
  }
}

}  // namespace

VolumeFormat volume_format_of(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return VolumeFormat::DicomDirectory;
  if (ends_with(path, ".nrrd") || ends_with(path, ".nhdr")) return VolumeFormat::Nrrd;
  if (ends_with(path, ".nii") || ends_with(path, ".nii.gz")) return VolumeFormat::Nifti;
  if (ends_with(path, ".mha") || ends_with(path, ".mhd")) return VolumeFormat::MetaImage;
  throw InvalidInput(path +
                     ": unsupported volume format (use .nrrd, .nhdr, .nii, .nii.gz, .mha, "
                     ".mhd or a DICOM series directory)");
}

void check_volume_header(const std::string& path, std::uint64_t max_voxels) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(path + ": no such file or directory");
  switch (volume_format_of(path)) {
    case VolumeFormat::Nrrd:
      check_nrrd(path, max_voxels);
      break;
    case VolumeFormat::Nifti:
      check_nifti(path, max_voxels);
      break;
    case VolumeFormat::MetaImage:
      check_metaimage(path, max_voxels);
      break;
    case VolumeFormat::DicomDirectory:
      break;  // checked through GDCM's own parsing
  }
}

}  // namespace refine
