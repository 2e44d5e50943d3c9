// NRRD (.nrrd, .nhdr) header check.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/volume/header_check_detail.h"
#include "refine/volume/nrrd_ascii.h"

namespace refine::header_check_detail {

std::optional<NrrdAsciiData> check_nrrd(const std::string& path, const VolumeReadOptions& options) {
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
  const std::uint64_t voxels = checked_voxel_count(path, sizes, options.max_voxels);
  const std::string type = get("type");
  const NrrdScalar scalar = nrrd_scalar(type);
  if (scalar.bytes == 0)
    fail(path, "field 'type' is '" + type + "', not a scalar type refine-mesh reads");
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
    data_path = data_file_path(path, data_file, options.allow_data_file_anywhere);
  } else {
    if (!ended) fail(path, "header does not end with a blank line and names no data file");
    offset = consumed;
  }
  std::uint64_t byte_skip = 0;
  const std::string skip = get("byte skip");
  if (!skip.empty() && skip != "-1") {
    const auto s = parse_numbers(path, "byte skip", skip);
    if (s.size() != 1 || s[0] < 0 || s[0] != std::floor(s[0]) || s[0] > 0x1p50)
      fail(path, "field 'byte skip' must be -1 or one integer >= 0");
    byte_skip = static_cast<std::uint64_t>(s[0]);
  }
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(scalar.bytes);
  if (encoding == "raw") {
    require_raw_data(path, data_path, offset + byte_skip, needed);
  } else if (encoding == "gzip" || encoding == "gz") {
    require_data(path, inflated_size(path, data_path, offset + byte_skip, needed).bytes, needed);
  } else if (encoding == "ascii" || encoding == "text" || encoding == "txt") {
    if (skip == "-1") fail(path, "'byte skip: -1' is meaningless for ASCII data");
    std::uint64_t line_skip = 0;
    const std::string lines = get("line skip");
    if (!lines.empty()) {
      const auto l = parse_numbers(path, "line skip", lines);
      if (l.size() != 1 || l[0] < 0 || l[0] != std::floor(l[0]) || l[0] > 0x1p50)
        fail(path, "field 'line skip' must be one integer >= 0");
      line_skip = static_cast<std::uint64_t>(l[0]);
    }
    // At least one character and one separator per value, checked before any allocation.
    const std::uintmax_t total = file_size_of(data_path);
    const std::uint64_t available = total > offset ? total - offset : 0;
    if (available + 1 < 2 * voxels) {
      std::ostringstream m;
      m << "data is truncated: " << voxels << " ASCII values need at least " << 2 * voxels - 1
        << " bytes, the " << (data_path == path ? "file" : "data file '" + data_path + "'")
        << " holds " << available;
      fail(path, m.str());
    }
    return NrrdAsciiData{path, data_path, offset, line_skip, byte_skip, voxels, scalar, type};
  } else {
    fail(path, "encoding '" + encoding + "' is not supported (use raw, gzip or ascii)");
  }
  return std::nullopt;
}

}  // namespace refine::header_check_detail
