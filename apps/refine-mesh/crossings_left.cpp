#include "crossings_left.h"

#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "refine/core/log.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "second_run.h"

namespace refine {

std::string handles_cut_text(const ExcisionStats& x) {
  return x.handles_cut > 0 ? fmt::format(
                                 "; {} thin handle(s) the mesh crossed itself through cut, "
                                 "--cut-handles off keeps them",
                                 x.handles_cut)
                           : std::string();
}

std::optional<Mesh> cut_out_crossings(const Mesh& mesh, const RunConfig& config,
                                      const Volume& volume, const std::string& source,
                                      ExcisionStats& stats) {
  TriangleSoup soup = mesh.to_soup();
  std::vector<char> on_cap = mesh.scan_cap_flags();
  // A handle through which the mesh crosses itself may go where handles may be cut at all.
  stats = excise_crossings(soup, on_cap, {&volume, capture_distance_mm(config, volume), {}},
                           config.protocol.may_cut_handles());
  const DiskExcisionStats& d = stats.disks;
  if (d.places > 0)
    logger()->info(
        "{}: {} places of crossing pairs, {} cut out as disks and filled again; of the rest "
        "{} too large, {} at a hole or scan cap, {} with a rim touching itself, {} no disks, {} without a "
        "patch, {} with every patch crossing the mesh; {} pairs of those then cut alone",
        source, d.places, d.cut, d.too_large, d.at_hole, d.rim_not_simple, d.not_disks, d.no_patch,
        d.crossing, d.pairs_cut_alone);
  if (!stats.applied) return std::nullopt;
  Mesh cut = Mesh::from_soup(soup, source);
  cut.set_scan_cap_flags(on_cap);
  cut.add_handles_cut(mesh.handles_cut() + stats.handles_cut);
  return cut;
}

std::optional<ProtocolResult> excise_crossings_left(const ProtocolResult& result,
                                                    CrossingsLeft& left, const RunConfig& config,
                                                    const Volume& volume,
                                                    const ScaleSpaceEdgeDetector& detector,
                                                    const ProtocolParams& params,
                                                    const RowCallback& on_row) {
  auto log = logger();
  const int crossings = left.after;
  ExcisionStats x;
  std::optional<Mesh> cut = cut_out_crossings(result.mesh, config, volume, "refined mesh", x);
  if (!cut || x.after >= crossings) {
    log->info(
        "{} crossing pairs left after the protocol; cutting them out and filling the holes "
        "again would not cross less, or would change the topology or leave a new hole",
        crossings);
    return std::nullopt;
  }
  log->warn(
      "{} crossing pairs left after the protocol; {} after cutting out {} triangles around "
      "them and filling the holes with {} ({} holes open, {} of them grown by the cut{}); the "
      "protocol runs again on that mesh",
      crossings, x.after, x.removed_triangles, x.added_triangles, x.open_loops, x.holes_grown,
      handles_cut_text(x));
  ProtocolResult again = run_again(result, *cut, detector, params, on_row);
  const int now = count_self_intersections(again.mesh);
  if (now >= crossings || (result.target_reached && !again.target_reached)) {
    log->info(
        "the protocol's second run {} ({} crossing pairs); the first run's mesh is kept",
        now >= crossings ? "does not cross itself less" : "misses the target the first reached",
        now);
    return std::nullopt;
  }
  left.after = now;
  left.excised_triangles = x.removed_triangles;
  again.stop_reason = "after cutting out the " + std::to_string(crossings) +
                      " crossing pairs a first run left: " + again.stop_reason;
  return again;
}

}  // namespace refine
