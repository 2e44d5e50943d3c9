#include "crossings_left.h"

#include <algorithm>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "refine/core/log.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {
namespace {

// The state the last ED left at each vertex, carried by position to the cut mesh (the cut
// keeps every vertex it does not remove in its place): the second run's first ED then starts
// each vertex at the scale of its motion, as any later ED does, instead of searching from D,
// where a vertex on its edge could be drawn to a neighbouring one. Patch vertices start afresh.
void carry_ed_state(const Mesh& from, Mesh& to) {
  struct State {
    Vec3 ed_position, wall_clear_at;
    double travel_mm, wall_thickness_mm;
    EdgeStatus status;
    bool held_back;
  };
  std::map<std::array<double, 3>, State> by_position;
  for (const VertexHandle v : from.vertices()) {
    const Vec3& p = from.point(v);
    by_position.emplace(std::array<double, 3>{p.x, p.y, p.z},
                        State{from.ed_position(v), from.wall_clear_at(v), from.travel_mm(v),
                              from.wall_thickness_mm(v), from.edge_status(v), from.held_back(v)});
  }
  for (const VertexHandle v : to.vertices()) {
    const Vec3& p = to.point(v);
    const auto it = by_position.find({p.x, p.y, p.z});
    if (it == by_position.end()) continue;
    to.ed_position(v) = it->second.ed_position;
    to.wall_clear_at(v) = it->second.wall_clear_at;
    to.travel_mm(v) = it->second.travel_mm;
    to.wall_thickness_mm(v) = it->second.wall_thickness_mm;
    to.edge_status(v) = it->second.status;
    to.set_held_back(v, it->second.held_back);
  }
}

}  // namespace

std::optional<Mesh> cut_out_crossings(const Mesh& mesh, const RunConfig& config,
                                      const Volume& volume, const std::string& source,
                                      ExcisionStats& stats) {
  TriangleSoup soup = mesh.to_soup();
  std::vector<char> on_cap(mesh.n_vertices(), 0);
  for (const VertexHandle v : mesh.vertices()) on_cap[v.idx()] = mesh.on_scan_cap(v);
  stats = excise_crossings(soup, on_cap, {&volume, capture_distance_mm(config, volume), {}});
  if (!stats.applied) return std::nullopt;
  Mesh cut = Mesh::from_soup(soup, source);
  for (const VertexHandle v : cut.vertices()) cut.set_on_scan_cap(v, on_cap[v.idx()]);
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
  carry_ed_state(result.mesh, *cut);
  log->warn(
      "{} crossing pairs left after the protocol; {} after cutting out {} triangles around "
      "them and filling the holes with {} ({} holes open, {} of them grown by the cut); the "
      "protocol runs again on that mesh",
      crossings, x.after, x.removed_triangles, x.added_triangles, x.open_loops, x.holes_grown);
  // The second run has the cycles the first left (at least one): --max-cycles bounds both.
  int cycles_used = 0;
  for (const StepRow& row : result.rows) cycles_used += row.operation == "ED";
  ProtocolParams second = params;
  second.max_cycles = std::max(1, params.max_cycles - std::max(0, cycles_used - 1));
  ProtocolResult again = run_protocol(*cut, detector, second, on_row);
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
  // One record of both runs: the input's figures, every row, the time of both.
  again.initial_quality = result.initial_quality;
  again.initial_topology = result.initial_topology;
  std::vector<StepRow> rows = result.rows;
  rows.insert(rows.end(), again.rows.begin(), again.rows.end());
  again.rows = std::move(rows);
  again.inverted_total += result.inverted_total;
  again.seconds.edge_detection += result.seconds.edge_detection;
  again.seconds.edge_swap += result.seconds.edge_swap;
  again.seconds.smoothing += result.seconds.smoothing;
  again.seconds.remesh += result.seconds.remesh;
  again.seconds.measure += result.seconds.measure;
  again.stop_reason = "after cutting out the " + std::to_string(crossings) +
                      " crossing pairs a first run left: " + again.stop_reason;
  return again;
}

}  // namespace refine
