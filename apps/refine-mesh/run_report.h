#pragma once
// The JSON report of a run (--report): the options as the run used them (from the option
// table), the inputs with their digests, what the repair stage changed, the crossings, and the
// protocol's result (refine/protocol/report.h writes it).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "input_mesh.h"
#include "options.h"
#include "refine/ops/blur_estimator.h"
#include "refine/protocol/protocol.h"

namespace refine {

// `timings`: (stage, seconds) measured around the protocol; `crossings_after`: crossing
// triangle pairs of the refined mesh.
// `blur`: the estimate when --psf auto made one; `psf_used_mm`: the PSF per grid axis ED used.
void write_run_report(const RunConfig& config, const ResolvedOptions& resolved,
                      const std::vector<double>& scales_mm, const InputMesh& input,
                      const ProtocolResult& result, int crossings_after,
                      const std::optional<BlurEstimate>& blur, const Vec3& psf_used_mm,
                      const std::vector<std::pair<std::string, double>>& timings);

// The report's `parameters` as (key, JSON text) pairs, for the QC page.
std::vector<std::pair<std::string, std::string>> report_parameters_text(
    const RunConfig& config, const ResolvedOptions& resolved, const std::vector<double>& scales_mm);

}  // namespace refine
