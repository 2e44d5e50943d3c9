#include "refine/qc/qc_summary.h"

#include <fstream>
#include <nlohmann/json.hpp>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"

namespace refine {

void write_qc_summary(const std::string& path, const QcSummary& s) {
  const nlohmann::json j = {{"name", s.name},
                            {"exit_code", s.exit_code},
                            {"exit_status", s.exit_status},
                            {"vertices", s.vertices},
                            {"mean_q_area", s.mean_q_area},
                            {"min_angle_deg", s.min_angle_deg},
                            {"edge_fit_mean_mm", s.edge_fit_mean_mm},
                            {"edge_fit_p95_mm", s.edge_fit_p95_mm},
                            {"warnings", s.warnings}};
  write_file_atomically(path, [&](std::ostream& o) { o << j.dump(2) << '\n'; });
}

QcSummary read_qc_summary(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InvalidInput(path + ": cannot be read (no QC summary: did the run write --qc?)");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    QcSummary s;
    s.name = j.at("name").get<std::string>();
    s.exit_code = j.at("exit_code").get<int>();
    s.exit_status = j.at("exit_status").get<std::string>();
    s.vertices = j.at("vertices").get<int>();
    s.mean_q_area = j.at("mean_q_area").get<double>();
    s.min_angle_deg = j.at("min_angle_deg").get<double>();
    s.edge_fit_mean_mm = j.at("edge_fit_mean_mm").get<double>();
    s.edge_fit_p95_mm = j.at("edge_fit_p95_mm").get<double>();
    s.warnings = j.at("warnings").get<std::vector<std::string>>();
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw InvalidInput(path + ": not a QC summary (" + e.what() + ")");
  }
}

}  // namespace refine
