#pragma once
// ASCII NRRD voxels (`encoding: ascii`, `text`, `txt`), parsed by refine-mesh itself: ITK
// 5.2's NRRD reader scans each token into a fixed stack buffer (a long token, such as a data
// file of NUL bytes, smashes its stack) and reads missing values as zeros.
#include <cstdint>
#include <string>
#include <vector>

namespace refine {

struct NrrdScalar {
  int bytes = 0;  // 0: not a scalar type
  bool floating = false, is_signed = false;
};

// The NRRD type name's scalar type ("short", "uint8", "double", ...).
NrrdScalar nrrd_scalar(const std::string& type_name);

struct NrrdAsciiData {
  std::string header, data_path;  // data_path is the header itself for inline data
  std::uint64_t offset = 0;       // where the data (or the lines to skip) start
  std::uint64_t line_skip = 0, byte_skip = 0;
  std::uint64_t count = 0;  // voxels the header's sizes declare
  NrrdScalar type;
  std::string type_name;
};

// Exactly `count` numbers separated by whitespace or commas, each representable in the type;
// throws InvalidInput naming the header (and the data file) and the first bad element's index.
std::vector<float> read_nrrd_ascii(const NrrdAsciiData& d);

}  // namespace refine
