// MetaImage (.mha, .mhd) header check.
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/volume/header_check_detail.h"

namespace refine::header_check_detail {

void check_metaimage(const std::string& path, const VolumeReadOptions& options) {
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
  const std::uint64_t voxels = checked_voxel_count(path, sizes, options.max_voxels);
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
    data_path = data_file_path(path, data_file, options.allow_data_file_anywhere);
    offset = 0;
  }
  const std::uint64_t needed = voxels * static_cast<std::uint64_t>(bt->second);
  // HeaderSize: bytes to skip in a data file, or -1 for "the data end the file". MetaIO reads
  // other values (negative, beyond int) from wherever they land.
  const std::string header_size = get("headersize");
  if (!header_size.empty()) {
    const auto h = parse_numbers(path, "HeaderSize", header_size);
    if (h.size() != 1 || h[0] != std::floor(h[0]) || h[0] < -1 || h[0] > 0x1p31 - 1)
      fail(path, "field 'HeaderSize' must be -1 or one integer >= 0");
    if (h[0] > 0 && data_path != path) offset = static_cast<std::uint64_t>(h[0]);
  }
  if (compressed) {
    const Inflated z = inflated_size(path, data_path, offset, needed);
    require_data(path, z.bytes, needed);
    // MetaIO inflates only CompressedDataSize bytes and fills the rest with zeros, silently.
    // (A size beyond the file MetaIO reports itself; read_volume turns that into an error.)
    const std::string declared = get("compresseddatasize");
    if (!declared.empty()) {
      const auto d = parse_numbers(path, "CompressedDataSize", declared);
      if (d.size() != 1 || d[0] < static_cast<double>(z.compressed)) {
        std::ostringstream m;
        m << "CompressedDataSize " << declared << " is smaller than the compressed stream ("
          << z.compressed << " bytes)";
        fail(path, m.str());
      }
    }
  } else {
    require_raw_data(path, data_path, offset, needed);
  }
}

}  // namespace refine::header_check_detail
