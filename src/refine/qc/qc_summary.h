#pragma once
// The few numbers of a run that the batch index shows, written beside the run's QC page
// (summary.json) so that the index reads them without parsing HTML.
#include <string>
#include <vector>

namespace refine {

struct QcSummary {
  std::string name;  // the run, as the page's title names it
  int exit_code = 0;
  std::string exit_status;  // the exit code in words
  int vertices = 0;
  double mean_q_area = 0, min_angle_deg = 0;
  double edge_fit_mean_mm = 0, edge_fit_p95_mm = 0;  // unsigned distances to the edge
  std::vector<std::string> warnings;
};

void write_qc_summary(const std::string& path, const QcSummary& s);
// Throws InvalidInput naming `path` when it is missing or not a summary.
QcSummary read_qc_summary(const std::string& path);

}  // namespace refine
