#include "refine/volume/nrrd_ascii.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "refine/core/errors.h"

namespace refine {
namespace {

// No number a NRRD writer produces is longer than this; a longer token is not a number.
constexpr std::size_t kMaxToken = 64;

bool separator(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == '\f' || c == '\v';
}

}  // namespace

NrrdScalar nrrd_scalar(const std::string& type_name) {
  static const std::map<std::string, NrrdScalar> types = [] {
    std::map<std::string, NrrdScalar> m;
    auto add = [&m](std::initializer_list<const char*> names, NrrdScalar s) {
      for (const char* n : names) m[n] = s;
    };
    add({"signed char", "int8", "int8_t"}, {1, false, true});
    add({"uchar", "unsigned char", "uint8", "uint8_t"}, {1, false, false});
    add({"short", "short int", "signed short", "signed short int", "int16", "int16_t"},
        {2, false, true});
    add({"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"},
        {2, false, false});
    add({"int", "signed int", "int32", "int32_t"}, {4, false, true});
    add({"uint", "unsigned int", "uint32", "uint32_t"}, {4, false, false});
    add({"longlong", "long long", "long long int", "signed long long", "signed long long int",
         "int64", "int64_t"},
        {8, false, true});
    add({"ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t"},
        {8, false, false});
    add({"float"}, {4, true, true});
    add({"double"}, {8, true, true});
    return m;
  }();
  std::string l = type_name;
  std::transform(l.begin(), l.end(), l.begin(), [](unsigned char c) { return std::tolower(c); });
  const auto it = types.find(l);
  return it == types.end() ? NrrdScalar{} : it->second;
}

std::vector<float> read_nrrd_ascii(const NrrdAsciiData& d) {
  const std::string where =
      d.data_path == d.header ? std::string() : "data file '" + d.data_path + "': ";
  auto fail = [&](const std::string& what) { throw InvalidInput(d.header + ": " + where + what); };
  std::ifstream in(d.data_path, std::ios::binary);
  if (!in) throw IoError(d.header + ": cannot open " + where + "for reading");
  in.seekg(static_cast<std::streamoff>(d.offset));
  for (std::uint64_t l = 0; l < d.line_skip; ++l)
    if (!in.ignore(std::numeric_limits<std::streamsize>::max(), '\n'))
      fail("ends within the " + std::to_string(d.line_skip) + " lines to skip");
  if (!in.ignore(static_cast<std::streamsize>(d.byte_skip)) ||
      in.gcount() != static_cast<std::streamsize>(d.byte_skip))
    fail("ends within the " + std::to_string(d.byte_skip) + " bytes to skip");

  // Integer types hold integers within their range (ITK would wrap or truncate others).
  const double lo = d.type.floating    ? -HUGE_VAL
                    : d.type.is_signed ? -std::ldexp(1.0, 8 * d.type.bytes - 1)
                                       : 0.0;
  const double hi = d.type.floating    ? HUGE_VAL
                    : d.type.is_signed ? std::ldexp(1.0, 8 * d.type.bytes - 1) - 1
                                       : std::ldexp(1.0, 8 * d.type.bytes) - 1;
  std::vector<float> voxels;
  voxels.reserve(d.count);
  std::string token;
  auto finish_token = [&] {
    if (token.empty()) return;
    const std::size_t i = voxels.size();
    if (i == d.count) {
      std::ostringstream m;
      m << "holds more values than the " << d.count << " the header's sizes declare";
      fail(m.str());
    }
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    const bool integral = d.type.floating || (std::floor(v) == v && v >= lo && v <= hi);
    // Voxels are floats: a finite value beyond their range has no float to become.
    const bool fits = !std::isfinite(v) || std::abs(v) <= std::numeric_limits<float>::max();
    if (token.size() > kMaxToken || end == token.c_str() || *end != '\0' || !integral || !fits) {
      std::string shown;
      for (char c : token.substr(0, 20))
        shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
      std::ostringstream m;
      m << "element " << i << " is '" << shown << (token.size() > 20 ? "..." : "")
        << "', not a value of type " << d.type_name;
      fail(m.str());
    }
    voxels.push_back(static_cast<float>(v));
    token.clear();
  };
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    for (std::size_t k = 0; k < got; ++k) {
      const char c = buf[k];
      if (separator(c)) {
        finish_token();
      } else {
        token += c;
        if (token.size() > kMaxToken) finish_token();  // reports it as not a number
      }
    }
  }
  finish_token();
  if (voxels.size() != d.count) {
    std::ostringstream m;
    m << "data is truncated: the header's sizes declare " << d.count << " values, the data holds "
      << voxels.size();
    fail(m.str());
  }
  return voxels;
}

}  // namespace refine
