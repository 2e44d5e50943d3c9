#include "refine/qc/colour_map.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "refine/qc/html.h"

namespace refine {
namespace {

Rgb mix(const Rgb* stops, int count, double t) {
  const double x = std::clamp(t, 0.0, 1.0) * (count - 1);
  const int i = std::min(static_cast<int>(x), count - 2);
  const double f = x - i;
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = static_cast<std::uint8_t>(std::lround(stops[i][k] * (1 - f) + stops[i + 1][k] * f));
  return c;
}

}  // namespace

Rgb colour_of(ColourMap map, double t) {
  static const Rgb diverging[] = {{40, 70, 200}, {245, 245, 245}, {200, 30, 30}};
  static const Rgb sequential[] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  if (std::isnan(t)) return {128, 128, 128};
  return map == ColourMap::Diverging ? mix(diverging, 3, t) : mix(sequential, 5, t);
}

std::string colour_bar_svg(ColourMap map, double lo, double hi, const std::string& label) {
  const int width = 300, bar = 260;
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"colour-bar\" width=\"" << width
    << "\" height=\"44\" font-family=\"sans-serif\" font-size=\"10\">";
  for (int i = 0; i < bar; i += 4) {
    const Rgb c = colour_of(map, (i + 2.0) / bar);
    o << "<rect x=\"" << 20 + i << "\" y=\"4\" width=\"4\" height=\"14\" fill=\"rgb(" << int(c[0])
      << ',' << int(c[1]) << ',' << int(c[2]) << ")\"/>";
  }
  o << "<text x=\"20\" y=\"30\" text-anchor=\"middle\">" << format_number(lo, 3)
    << "</text><text x=\"" << 20 + bar << "\" y=\"30\" text-anchor=\"middle\">"
    << format_number(hi, 3) << "</text><text x=\"" << 20 + bar / 2
    << "\" y=\"41\" text-anchor=\"middle\">" << html_escape(label) << "</text></svg>";
  return o.str();
}

}  // namespace refine
