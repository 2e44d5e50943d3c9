#include "refine/protocol/report.h"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>

#include "refine/core/atomic_file.h"

namespace refine {

// "changes" counts connectivity changes: swaps for ES, splits + collapses for RM.
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(17);  // every double reads back exactly
  s << v;
  return s.str();
}

}  // namespace

std::string json_number(double v) {
  return num(v);
}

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
  int held = 0;
  for (const StepRow& r : result.rows) {
    if (r.operation == "ED") last_ed = &r;
    held += r.held_back;
  }
  const std::string ed =
      last_ed ? edge_status_summary(last_ed->edge_status) : std::string("no ED step");
  return "last ED: " + ed +
         "; moves held back so that no triangles cross: " + std::to_string(held) + " over the run";
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          out += b;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

namespace {

void write_quality(std::ostream& o, const MeshQuality& q) {
  auto stat = [&](const char* name, const Statistic& s, bool last = false) {
    o << "    \"" << name << "\": {\"mean\": " << num(s.mean) << ", \"min\": " << num(s.min)
      << ", \"p5\": " << num(s.p5) << ", \"max\": " << num(s.max) << "}" << (last ? "\n" : ",\n");
  };
  o << "{\n";
  stat("q_area", q.q_area);
  stat("q_angle", q.q_angle);
  stat("q_length", q.q_length);
  stat("min_angle_deg", q.min_angle_deg);
  stat("max_angle_deg", q.max_angle_deg);
  o << "    \"q_area_histogram\": [";
  for (int i = 0; i < 10; ++i) o << (i ? ", " : "") << q.q_area_histogram[i];
  o << "],\n    \"valence_histogram\": {";
  bool first = true;
  for (const auto& [v, n] : q.valence_histogram) {
    o << (first ? "" : ", ") << "\"" << v << "\": " << n;
    first = false;
  }
  o << "}\n  }";
}

}  // namespace

void write_report(const std::string& path, const ProtocolResult& result,
                  const std::vector<std::pair<std::string, std::string>>& parameters,
                  const std::vector<std::pair<std::string, double>>& timings,
                  const std::vector<ReportInput>& inputs,
                  const std::vector<std::pair<std::string, std::string>>& sections) {
  write_file_atomically(path, [&](std::ostream& o) {
    o << "{\n  \"tool\": \"refine-mesh\",\n  \"version\": " << json_string(REFINE_VERSION)
      << ",\n  \"parameters\": {";
    for (std::size_t i = 0; i < parameters.size(); ++i)
      o << (i ? ",\n    " : "\n    ") << json_string(parameters[i].first) << ": "
        << parameters[i].second;
    o << "\n  },\n  \"inputs\": [";
    for (std::size_t i = 0; i < inputs.size(); ++i)
      o << (i ? ",\n    " : "\n    ") << "{\"role\": " << json_string(inputs[i].role)
        << ", \"path\": " << json_string(inputs[i].path) << ", \"bytes\": " << inputs[i].bytes
        << ", \"sha256\": " << json_string(inputs[i].sha256) << "}";
    o << "\n  ],\n  \"target_reached\": " << (result.target_reached ? "true" : "false")
      << ",\n  \"stop_reason\": " << json_string(result.stop_reason)
      << ",\n  \"inverted_triangles_total\": " << result.inverted_total;
    for (const auto& [key, value] : sections) o << ",\n  " << json_string(key) << ": " << value;
    std::vector<std::pair<std::string, double>> all = timings;
    all.insert(all.end(), {{"edge_detection", result.seconds.edge_detection},
                           {"edge_swap", result.seconds.edge_swap},
                           {"smoothing", result.seconds.smoothing},
                           {"remesh", result.seconds.remesh},
                           {"measure", result.seconds.measure}});
    o << ",\n  \"seconds\": {";
    for (std::size_t i = 0; i < all.size(); ++i)
      o << (i ? ", " : "") << json_string(all[i].first) << ": " << num(all[i].second);
    o << "},\n  \"steps\": [";
    for (std::size_t i = 0; i < result.rows.size(); ++i) {
      const StepRow& r = result.rows[i];
      o << (i ? ",\n    " : "\n    ") << "{\"operation\": " << json_string(r.operation)
        << ", \"vertices\": " << r.vertices << ", \"triangles\": " << r.triangles
        << ", \"mean_min_angle_deg\": " << num(r.mean_min_angle_deg)
        << ", \"min_angle_deg\": " << num(r.min_angle_deg)
        << ", \"mean_edge_mm\": " << num(r.mean_edge_mm)
        << ", \"mean_q_area\": " << num(r.mean_q_area) << ", \"min_q_area\": " << num(r.min_q_area)
        << ", \"inaccuracy_mm\": " << num(r.inaccuracy_mm) << ", \"swaps\": " << r.swaps
        << ", \"splits\": " << r.splits << ", \"collapses\": " << r.collapses
        << ", \"rejected\": " << (r.rejected ? "true" : "false")
        << ", \"mean_move_mm\": " << num(r.mean_move_mm)
        << ", \"max_move_mm\": " << num(r.max_move_mm) << ", \"inverted\": " << r.inverted
        << ", \"held_back\": " << r.held_back;
      if (r.operation == "ED") {
        const EdgeStatusCounts& c = r.edge_status;
        o << ", \"edge_status\": {\"found\": " << c.found << ", \"crowded\": " << c.crowded
          << ", \"flat\": " << c.flat << ", \"outside\": " << c.outside
          << ", \"unbracketed\": " << c.unbracketed << ", \"capture_limit\": " << c.capture_limit
          << ", \"thin_wall\": " << c.thin_wall << "}, \"wall_candidates\": " << r.wall_candidates
          << ", \"wall_density\": " << num(r.wall_density);
      }
      o << ", \"seconds\": " << num(r.seconds) << "}";
    }
    auto topology = [&](const TopologySummary& t, const Statistic& edge) {
      o << "{\"vertices\": " << t.vertices << ", \"triangles\": " << t.triangles
        << ", \"components\": " << t.components << ", \"genus\": " << t.genus
        << ", \"closed\": " << (t.closed() ? "true" : "false")
        << ", \"mean_edge_mm\": " << num(edge.mean)
        << ", \"edge_mm\": {\"mean\": " << num(edge.mean) << ", \"min\": " << num(edge.min)
        << ", \"p5\": " << num(edge.p5) << ", \"max\": " << num(edge.max) << "}}";
    };
    o << "\n  ],\n  \"topology_before\": ";
    topology(result.initial_topology, result.initial_quality.edge_mm);
    o << ",\n  \"topology_after\": ";
    topology(result.final_topology, result.final_quality.edge_mm);
    o << ",\n  \"quality_before\": ";
    write_quality(o, result.initial_quality);
    o << ",\n  \"quality_after\": ";
    write_quality(o, result.final_quality);
    o << "\n}\n";
  });
}

}  // namespace refine
