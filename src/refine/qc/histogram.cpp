#include "refine/qc/histogram.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "refine/qc/html.h"

namespace refine {

std::vector<double> even_edges(double lo, double hi, int bins) {
  std::vector<double> e(bins + 1);
  for (int i = 0; i <= bins; ++i) e[i] = lo + (hi - lo) * i / bins;
  return e;
}

std::vector<int> bin_counts(const std::vector<double>& values, const std::vector<double>& edges) {
  const int bins = static_cast<int>(edges.size()) - 1;
  std::vector<int> counts(std::max(bins, 0), 0);
  if (bins <= 0) return counts;
  for (double v : values) {
    if (std::isnan(v)) continue;
    const int b = static_cast<int>(std::upper_bound(edges.begin(), edges.end(), v) - edges.begin());
    ++counts[std::clamp(b - 1, 0, bins - 1)];
  }
  return counts;
}

std::string histogram_svg(const Histogram& h) {
  const int bins = static_cast<int>(h.edges.size()) - 1;
  const int series = static_cast<int>(h.series.size());
  const int left = 48, right = 12, top = 28, plot_h = 150, bottom = top + plot_h;
  const int group = std::max(8, std::min(36, 480 / std::max(bins, 1)));
  const int width = left + bins * group + right, height = bottom + 40;
  int most = 1;
  for (const auto& s : h.series)
    for (int c : s.counts) most = std::max(most, c);
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"histogram\" width=\"" << width
    << "\" height=\"" << height << "\" viewBox=\"0 0 " << width << ' ' << height
    << "\" font-family=\"sans-serif\" font-size=\"10\">\n<title>" << html_escape(h.title)
    << "</title>\n<text x=\"" << left << "\" y=\"14\" font-size=\"12\">" << html_escape(h.title)
    << "</text>\n";
  int legend_x = width - right;
  for (int s = series - 1; s >= 0; --s) {
    legend_x -= 8 + 7 * static_cast<int>(h.series[s].name.size()) + 14;
    o << "<rect x=\"" << legend_x << "\" y=\"6\" width=\"10\" height=\"10\" fill=\""
      << h.series[s].colour << "\"/><text x=\"" << legend_x + 13 << "\" y=\"15\">"
      << html_escape(h.series[s].name) << "</text>\n";
  }
  o << "<text x=\"4\" y=\"" << top + 8 << "\">" << most << "</text>\n<line x1=\"" << left
    << "\" y1=\"" << bottom << "\" x2=\"" << left + bins * group << "\" y2=\"" << bottom
    << "\" stroke=\"black\"/>\n";
  const double bar = (group - 2.0) / std::max(series, 1);
  for (int b = 0; b < bins; ++b) {
    const int x = left + b * group;
    for (int s = 0; s < series; ++s) {
      const int count = b < static_cast<int>(h.series[s].counts.size()) ? h.series[s].counts[b] : 0;
      const double bh = static_cast<double>(plot_h) * count / most;
      o << "<rect class=\"series-" << html_escape(h.series[s].name) << "\" data-count=\"" << count
        << "\" data-lo=\"" << h.edges[b] << "\" data-hi=\"" << h.edges[b + 1] << "\" x=\""
        << x + 1 + s * bar << "\" y=\"" << bottom - bh << "\" width=\"" << bar << "\" height=\""
        << bh << "\" fill=\"" << h.series[s].colour << "\"><title>" << html_escape(h.series[s].name)
        << ": " << count << " in [" << format_number(h.edges[b]) << ", "
        << format_number(h.edges[b + 1]) << ")</title></rect>\n";
    }
  }
  // Edge labels, thinned to about eight.
  const int every = std::max(1, bins / 8);
  for (int b = 0; b <= bins; b += every)
    o << "<text x=\"" << left + b * group << "\" y=\"" << bottom + 13
      << "\" text-anchor=\"middle\">" << format_number(h.edges[b], 3) << "</text>\n";
  o << "<text x=\"" << left + bins * group / 2 << "\" y=\"" << bottom + 30
    << "\" text-anchor=\"middle\">" << html_escape(h.x_label) << "</text>\n</svg>\n";
  return o.str();
}

}  // namespace refine
