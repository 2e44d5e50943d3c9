#pragma once
// Runs a program as a child process and measures what it cost: wall time and the child's own
// peak resident memory (from wait4), so that the benchmark's phantom generation does not
// pollute the figure.
#include <string>
#include <vector>

namespace refine::bench {

struct ChildRun {
  int exit_code = -1;  // -1: did not start or was killed by a signal
  double wall_s = 0;
  double peak_rss_mb = 0;
};

// argv[0] is the program path; stdout goes to `stdout_path` (stderr is inherited).
ChildRun run_child(const std::vector<std::string>& argv, const std::string& stdout_path);

}  // namespace refine::bench
