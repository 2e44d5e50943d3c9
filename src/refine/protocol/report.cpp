#include "refine/protocol/report.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>

#include "refine/core/atomic_file.h"

namespace refine {

std::string table_header() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-8s %8s %8s %9s %8s %7s %7s %8s %11s %7s %10s %10s %5s %6s",
                "step", "vertices", "tris", "minang°", "min°", "mean q", "min q", "edge mm",
                "inacc (mm)", "changes", "mean mv", "max mv", "inv", "held");
  return buf;
}

std::string table_row(const StepRow& r) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-8s %8d %8d %9.2f %8.2f %7.4f %7.4f %8.4f %11.5f %7d %10.5f %10.5f %5d %6d",
                r.operation.c_str(), r.vertices, r.triangles, r.mean_min_angle_deg, r.min_angle_deg,
                r.mean_q_area, r.min_q_area, r.mean_edge_mm, r.inaccuracy_mm,
                r.swaps + r.splits + r.collapses, r.mean_move_mm, r.max_move_mm, r.inverted,
                r.held_back);
  return buf;
}

std::string edge_status_summary(const EdgeStatusCounts& c) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%d found, %d crowded (thin wall), %d flat, %d outside the volume, %d without a "
                "maximum, %d at the capture limit, %d on a fitted thin wall",
                c.found, c.crowded, c.flat, c.outside, c.unbracketed, c.capture_limit, c.thin_wall);
  return buf;
}

std::string table_footer(const ProtocolResult& result) {
  const StepRow* last_ed = nullptr;
  int held = 0, released = 0;
  for (const StepRow& r : result.rows) {
    if (r.operation == "ED") last_ed = &r;
    held += r.held_back;
    released += r.released;
  }
  const std::string ed =
      last_ed ? edge_status_summary(last_ed->edge_status) : std::string("no ED step");
  return "last ED: " + ed +
         "; moves held back so that no triangles cross: " + std::to_string(held) +
         " over the run (" + std::to_string(released) +
         " more released by ED's search from their neighbours)";
}

namespace {

using Json = nlohmann::ordered_json;

Json statistic(const Statistic& s) {
  return {{"mean", s.mean}, {"min", s.min}, {"p5", s.p5}, {"max", s.max}};
}

Json quality(const MeshQuality& q) {
  Json valences = Json::object();
  for (const auto& [v, n] : q.valence_histogram) valences[std::to_string(v)] = n;
  return {{"q_area", statistic(q.q_area)},
          {"q_angle", statistic(q.q_angle)},
          {"q_length", statistic(q.q_length)},
          {"min_angle_deg", statistic(q.min_angle_deg)},
          {"max_angle_deg", statistic(q.max_angle_deg)},
          {"q_area_histogram", q.q_area_histogram},
          {"valence_histogram", valences}};
}

Json topology(const TopologySummary& t, const Statistic& edge) {
  return {{"vertices", t.vertices},     {"triangles", t.triangles},
          {"components", t.components}, {"genus", t.genus},
          {"closed", t.closed()},       {"boundary_loops", t.boundary_loops},
          {"mean_edge_mm", edge.mean},  {"edge_mm", statistic(edge)}};
}

// "changes" in the table counts connectivity changes: swaps for ES, splits + collapses for RM.
Json step(const StepRow& r) {
  Json j = {{"operation", r.operation},
            {"vertices", r.vertices},
            {"triangles", r.triangles},
            {"mean_min_angle_deg", r.mean_min_angle_deg},
            {"min_angle_deg", r.min_angle_deg},
            {"mean_edge_mm", r.mean_edge_mm},
            {"mean_q_area", r.mean_q_area},
            {"min_q_area", r.min_q_area},
            {"inaccuracy_mm", r.inaccuracy_mm},
            {"swaps", r.swaps},
            {"splits", r.splits},
            {"collapses", r.collapses},
            {"handles_cut", r.handles_cut},
            {"rejected", r.rejected},
            {"mean_move_mm", r.mean_move_mm},
            {"max_move_mm", r.max_move_mm},
            {"inverted", r.inverted},
            {"held_back", r.held_back}};
  if (r.operation == "ED") {
    const EdgeStatusCounts& c = r.edge_status;
    j["edge_status"] = {{"found", c.found},
                        {"crowded", c.crowded},
                        {"flat", c.flat},
                        {"outside", c.outside},
                        {"unbracketed", c.unbracketed},
                        {"capture_limit", c.capture_limit},
                        {"thin_wall", c.thin_wall}};
    j["wall_candidates"] = r.wall_candidates;
    j["released"] = r.released;
    j["gave_way"] = r.gave_way;
    j["motion_scale_starts"] = r.motion_scale_starts;
    j["shape_modelled"] = r.shape_modelled;
    j["bias_borrowed"] = r.bias_borrowed;
    j["wall_density"] = r.wall_density;
  }
  if (r.operation == "ED" || r.operation == "ES") {
    j["angle_repair_splits"] = r.angle_repair_splits;
    j["angle_repair_collapses"] = r.angle_repair_collapses;
    j["angle_repair_moves"] = r.angle_repair_moves;
  }
  j["seconds"] = r.seconds;
  return j;
}

}  // namespace

void write_report(const std::string& path, const ProtocolResult& result, const Json& parameters,
                  const std::vector<std::pair<std::string, double>>& timings,
                  const std::vector<ReportInput>& inputs, const Json& sections) {
  Json report = {{"tool", "refine-mesh"}, {"version", REFINE_VERSION}, {"parameters", parameters}};
  Json& in = report["inputs"] = Json::array();
  for (const ReportInput& i : inputs)
    in.push_back({{"role", i.role}, {"path", i.path}, {"bytes", i.bytes}, {"sha256", i.sha256}});
  report["target_reached"] = result.target_reached;
  report["stop_reason"] = result.stop_reason;
  report["inverted_triangles_total"] = result.inverted_total;
  for (const auto& [key, value] : sections.items()) report[key] = value;
  Json& seconds = report["seconds"] = Json::object();
  for (const auto& [stage, s] : timings) seconds[stage] = s;
  seconds["edge_detection"] = result.seconds.edge_detection;
  seconds["edge_swap"] = result.seconds.edge_swap;
  seconds["smoothing"] = result.seconds.smoothing;
  seconds["remesh"] = result.seconds.remesh;
  seconds["measure"] = result.seconds.measure;
  Json& steps = report["steps"] = Json::array();
  for (const StepRow& r : result.rows) steps.push_back(step(r));
  report["topology_before"] = topology(result.initial_topology, result.initial_quality.edge_mm);
  report["topology_after"] = topology(result.final_topology, result.final_quality.edge_mm);
  report["quality_before"] = quality(result.initial_quality);
  report["quality_after"] = quality(result.final_quality);
  // dump() writes the shortest text that reads back to the same double, and null for NaN
  // and infinities (JSON has no such numbers). Invalid UTF-8 in a path is replaced, not
  // thrown on: the report of a finished run is always written.
  const std::string text = report.dump(2, ' ', false, Json::error_handler_t::replace);
  write_file_atomically(path, [&](std::ostream& o) { o << text << '\n'; });
}

}  // namespace refine
