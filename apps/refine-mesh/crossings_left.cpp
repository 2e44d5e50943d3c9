#include "crossings_left.h"

#include <vector>

#include "refine/core/log.h"
#include "refine/mesh/crossing_excision.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {

std::optional<ProtocolResult> excise_crossings_left(const ProtocolResult& result,
                                                    CrossingsLeft& left, const RunConfig& config,
                                                    const Volume& volume,
                                                    const ScaleSpaceEdgeDetector& detector,
                                                    const ProtocolParams& params,
                                                    const RowCallback& on_row) {
  auto log = logger();
  const int crossings = left.after;
  TriangleSoup soup = result.mesh.to_soup();
  std::vector<char> on_cap(result.mesh.n_vertices(), 0);
  for (const VertexHandle v : result.mesh.vertices()) on_cap[v.idx()] = result.mesh.on_scan_cap(v);
  const ExcisionStats x =
      excise_crossings(soup, on_cap, {&volume, capture_distance_mm(config, volume)});
  if (!x.applied || x.after >= crossings) {
    log->info(
        "{} crossing pairs left after the protocol; cutting them out and filling the holes "
        "again would not cross less, or would change the topology or leave a new hole",
        crossings);
    return std::nullopt;
  }
  Mesh cut = Mesh::from_soup(soup, "refined mesh");
  for (const VertexHandle v : cut.vertices()) cut.set_on_scan_cap(v, on_cap[v.idx()]);
  log->warn(
      "{} crossing pairs left after the protocol; {} after cutting out {} triangles around "
      "them and filling the holes with {}; the protocol runs again on that mesh",
      crossings, x.after, x.removed_triangles, x.added_triangles);
  ProtocolResult again = run_protocol(cut, detector, params, on_row);
  const int now = count_self_intersections(again.mesh);
  if (now >= crossings) {
    log->info(
        "the protocol's second run crosses itself as much ({} pairs); its first result is kept",
        now);
    return std::nullopt;
  }
  left.after = now;
  left.excised_triangles = x.removed_triangles;
  return again;
}

}  // namespace refine
