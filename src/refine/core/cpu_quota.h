#pragma once
// How many CPUs this process may really use: the affinity mask (taskset, Slurm's cpusets)
// bounded by the cgroup CPU quota (containers, Slurm with cgroups), not the machine's cores.

namespace refine {

int available_cpus();

}  // namespace refine
