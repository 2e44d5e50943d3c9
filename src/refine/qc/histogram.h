#pragma once
// Histograms for the QC page, as inline SVG: one or more series (before / after) over the same
// bins, each bar carrying its count in a data-count attribute for tools and tests.
#include <string>
#include <vector>

namespace refine {

struct HistogramSeries {
  std::string name;    // CSS class "series-<name>" and the legend's text
  std::string colour;  // fill
  std::vector<int> counts;
};

struct Histogram {
  std::string title, x_label;
  std::vector<double> edges;  // bins [edges[i], edges[i+1]); one more edge than counts
  std::vector<HistogramSeries> series;
};

std::vector<double> even_edges(double lo, double hi, int bins);
// Counts of `values` per bin; values below or above the range go to the first or last bin
// (so the counts add up to the finite values), NaN is skipped.
std::vector<int> bin_counts(const std::vector<double>& values, const std::vector<double>& edges);
std::string histogram_svg(const Histogram& h);

}  // namespace refine
