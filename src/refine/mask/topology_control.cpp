#include "refine/mask/topology_control.h"

#include <chrono>

#include "refine/core/log.h"
#include "refine/mask/mask_components.h"
#include "refine/mask/morphology.h"

namespace refine {

TopologyControlStats control_topology(InsideMask& mask, const TopologyControlParams& params) {
  auto log = logger();
  auto t = std::chrono::steady_clock::now();
  // Logs the seconds since the previous stage.
  auto lap = [&](const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    log->debug("topology control: {} {:.2f} s", stage,
               std::chrono::duration<double>(now - t).count());
    t = now;
  };
  TopologyControlStats s;
  s.before = mask_topology(mask, params.threads);
  lap("topology before");
  s.closed_voxels = close_mask(mask, params.close_mm, params.threads);
  if (params.close_mm > 0) lap("closing");
  s.opened_voxels = open_mask(mask, params.open_mm, params.threads);
  if (params.open_mm > 0) lap("opening");
  if (params.fill_cavities) {
    s.filled = fill_cavities(mask);
    lap("cavity filling");
  }
  s.after = mask_topology(mask, params.threads);
  lap("topology after");
  return s;
}

}  // namespace refine
