#include "second_run.h"

#include <algorithm>
#include <array>
#include <map>

#include "refine/mesh/mesh.h"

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
    ShapeRemainder shape;
  };
  std::map<std::array<double, 3>, State> by_position;
  for (const VertexHandle v : from.vertices()) {
    const Vec3& p = from.point(v);
    by_position.emplace(std::array<double, 3>{p.x, p.y, p.z},
                        State{from.ed_position(v), from.wall_clear_at(v), from.travel_mm(v),
                              from.wall_thickness_mm(v), from.edge_status(v), from.held_back(v),
                              from.shape_remainder(v)});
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
    to.shape_remainder(v) = it->second.shape;
  }
}

}  // namespace

ProtocolResult run_again(const ProtocolResult& first, Mesh& changed,
                         const ScaleSpaceEdgeDetector& detector, const ProtocolParams& params,
                         const RowCallback& on_row, int min_cycles) {
  carry_ed_state(first.mesh, changed);
  // Each run's rows start with its initial row and an ED before its first cycle.
  int cycles_used = 0;
  for (const StepRow& row : first.rows)
    cycles_used += (row.operation == "ED") - (row.operation == "initial");
  ProtocolParams second = params;
  second.max_cycles =
      std::min(params.max_cycles,
               std::max(std::max(1, min_cycles), params.max_cycles - std::max(0, cycles_used)));
  ProtocolResult again = run_protocol(changed, detector, second, on_row);
  // One record of both runs: the input's figures, every row, the time of both.
  again.initial_quality = first.initial_quality;
  again.initial_topology = first.initial_topology;
  std::vector<StepRow> rows = first.rows;
  rows.insert(rows.end(), again.rows.begin(), again.rows.end());
  again.rows = std::move(rows);
  again.inverted_total += first.inverted_total;
  again.seconds.edge_detection += first.seconds.edge_detection;
  again.seconds.edge_swap += first.seconds.edge_swap;
  again.seconds.smoothing += first.seconds.smoothing;
  again.seconds.remesh += first.seconds.remesh;
  again.seconds.measure += first.seconds.measure;
  return again;
}

}  // namespace refine
