#include "refine/ops/point_spread.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "refine/core/errors.h"

namespace refine {
namespace {

double parse_sigma(const std::string& field, const std::string& whole) {
  const char* begin = field.c_str();
  char* end = nullptr;
  // Decimal numbers only: strtod would also take hexadecimal floats and "infinity".
  const bool decimal = field.find_first_not_of("0123456789.eE+- \t") == std::string::npos;
  const double v = decimal ? std::strtod(begin, &end) : 0.0;
  if (!decimal) end = const_cast<char*>(begin);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (field.empty() || end == begin || *end != '\0' || !std::isfinite(v) || v < 0)
    throw InvalidParameter("--psf '" + whole +
                           "': expected auto, a sigma in mm (>= 0), or three sigmas X,Y,Z in mm "
                           "along the volume's grid axes");
  return v;
}

}  // namespace

PointSpreadFunction parse_point_spread(const std::string& text) {
  PointSpreadFunction psf;
  std::string lower = text;
  for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (lower == "auto") return psf;
  psf.automatic = false;
  std::vector<std::string> fields;
  std::stringstream in(text);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(f);
  if (!text.empty() && text.back() == ',') fields.push_back("");
  if (fields.size() == 1) {
    const double s = parse_sigma(fields[0], text);
    psf.sigma_mm = {s, s, s};
  } else if (fields.size() == 3) {
    for (int i = 0; i < 3; ++i) psf.sigma_mm[i] = parse_sigma(fields[i], text);
  } else {
    parse_sigma("", text);  // throws the message
  }
  return psf;
}

std::string format_point_spread(const PointSpreadFunction& psf) {
  if (psf.automatic) return "auto";
  auto number = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  const Vec3& s = psf.sigma_mm;
  if (s.x == s.y && s.y == s.z) return number(s.x);
  return number(s.x) + "," + number(s.y) + "," + number(s.z);
}

Mat3 intrinsic_blur_covariance(const Volume& volume, const Vec3& psf_sigma_mm) {
  const Vec3& h = volume.spacing();
  const Mat3& r = volume.direction();  // columns: the grid axes in world coordinates
  Vec3 local;
  for (int i = 0; i < 3; ++i) local[i] = psf_sigma_mm[i] * psf_sigma_mm[i] + h[i] * h[i] / 12.0;
  Mat3 c{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int i = 0; i < 3; ++i) c[a][b] += r[a][i] * local[i] * r[b][i];
  return c;
}

}  // namespace refine

namespace refine {

double blurred_ball_shift(double s2, double h) {
  const double ah = std::abs(h);
  if (!(ah > 0)) return 0;
  const double x = 4 * s2 * s2 * ah * ah * ah * ah;
  const double delta = s2 * ah - (1 - std::sqrt(std::max(0.0, 1 - x))) / (2 * ah);
  return h > 0 ? delta : -delta;
}

}  // namespace refine
