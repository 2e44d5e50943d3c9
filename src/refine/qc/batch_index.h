#pragma once
// The batch index: one page over many runs' QC directories, a row per run (thumbnail, mean
// q_area, smallest angle, edge fit, exit code, warnings) linking each run's page, sortable
// by any column (a few lines of inline script; nothing loaded from elsewhere). A directory
// without a summary (the run failed before writing one) still gets its row, marked failed.
#include <string>
#include <vector>

namespace refine {

// Writes `output` (HTML) atomically; links are relative to its directory. Returns the number
// of rows marked failed (exit code other than 0, or no summary).
int write_batch_index(const std::string& output, const std::vector<std::string>& run_dirs);

}  // namespace refine
