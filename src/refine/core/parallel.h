#pragma once
// Deterministic data parallelism: items are split into fixed contiguous chunks, and each item
// is computed independently, so results never depend on the thread count.
#include <cstddef>
#include <functional>

namespace refine {

// Calls fn(i) for every i in [0, n) on up to `threads` threads (0 = the CPUs this process may
// use: affinity mask and cgroup quota, see cpu_quota.h).
// fn must only write state owned by item i. Rethrows the first exception from any worker.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

// `requested`, or the available CPUs when it is 0.
int effective_threads(int requested);

}  // namespace refine
