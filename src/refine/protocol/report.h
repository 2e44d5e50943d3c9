#pragma once
// The per-step table (the paper's table 1) and the JSON report.
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "refine/protocol/protocol.h"

namespace refine {

std::string table_header();
std::string table_row(const StepRow& row);
// The line under the table: the last ED's vertex statuses and the held-back moves.
std::string table_footer(const ProtocolResult& result);
std::string edge_status_summary(const EdgeStatusCounts& counts);

// An input file of the run, for provenance.
struct ReportInput {
  std::string role, path;  // role: volume, mesh, labels
  std::uint64_t bytes = 0;
  std::string sha256;  // of the file, or of a DICOM directory's listing (see sha256.h)
};

// `parameters` (an object) is what the caller echoes of its options; timings are (stage,
// seconds) pairs measured by the caller around the protocol (reading, writing), written next
// to the protocol's own stage times; the members of `sections` (an object) are further
// top-level entries of the caller (the input's repair, self-intersections). Numbers are
// written so that they read back exactly; a number that is not finite is written as null.
// The format is described by report.schema.json beside this file.
void write_report(const std::string& path, const ProtocolResult& result,
                  const nlohmann::ordered_json& parameters,
                  const std::vector<std::pair<std::string, double>>& timings,
                  const std::vector<ReportInput>& inputs, const nlohmann::ordered_json& sections);

}  // namespace refine
