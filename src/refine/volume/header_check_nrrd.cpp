// NRRD (.nrrd, .nhdr) header check.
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

}  // namespace refine::header_check_detail
