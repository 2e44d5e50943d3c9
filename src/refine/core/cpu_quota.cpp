#include "refine/core/cpu_quota.h"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace refine {
namespace {

// cgroup v2: "max 100000" (no limit) or "<quota> <period>" in /sys/fs/cgroup/cpu.max.
// cgroup v1: cpu.cfs_quota_us (-1 = no limit) over cpu.cfs_period_us.
double cgroup_cpu_limit() {
  {
    std::ifstream in("/sys/fs/cgroup/cpu.max");
    std::string quota;
    double period = 0;
    if (in >> quota >> period && quota != "max" && period > 0) {
      try {
        return std::stod(quota) / period;
      } catch (...) {
      }
    }
  }
  std::ifstream q("/sys/fs/cgroup/cpu/cpu.cfs_quota_us"), p("/sys/fs/cgroup/cpu/cpu.cfs_period_us");
  double quota = -1, period = 0;
  if (q >> quota && p >> period && quota > 0 && period > 0) return quota / period;
  return 0;
}

}  // namespace

int available_cpus() {
  int cpus = 0;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) cpus = CPU_COUNT(&set);
  if (cpus <= 0) cpus = static_cast<int>(std::thread::hardware_concurrency());
  if (cpus <= 0) cpus = 1;
  const double limit = cgroup_cpu_limit();
  // A quota of 1.5 CPUs keeps two busy threads at 75 %: round up, never below one.
  if (limit > 0) cpus = std::min(cpus, std::max(1, static_cast<int>(std::ceil(limit - 1e-9))));
  return cpus;
}

}  // namespace refine
