#pragma once
// The JSON report of a run (--report): the options as the run used them (from the option
// table), the inputs with their digests, what the repair stage changed, the crossings, and the
// protocol's result (refine/protocol/report.h writes it).
#include <string>
#include <utility>
#include <vector>

#include "input_mesh.h"
#include "options.h"
#include "refine/protocol/protocol.h"

namespace refine {

// `timings`: (stage, seconds) measured around the protocol; `crossings_after`: crossing
// triangle pairs of the refined mesh.
void write_run_report(const RunConfig& config, const ResolvedOptions& resolved,
                      const std::vector<double>& scales_mm, const InputMesh& input,
                      const ProtocolResult& result, int crossings_after,
                      const std::vector<std::pair<std::string, double>>& timings);

}  // namespace refine
