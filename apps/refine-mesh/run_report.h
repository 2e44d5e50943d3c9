#pragma once
// The JSON report of a run (--report): the options as the run used them (from the option
// table), the inputs with their digests, what the repair stage changed, the crossings, and the
// protocol's result (refine/protocol/report.h writes it).
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "crossings_left.h"
#include "holes_left.h"
#include "input_mesh.h"
#include "options.h"
#include "refine/ops/blur_estimator.h"
#include "refine/protocol/protocol.h"

namespace refine {

// `timings`: (stage, seconds) measured around the protocol; `crossings`: crossing triangle
// pairs after the protocol and of the mesh written, and the triangles cut out between; `holes`:
// the holes filled between a first and a second run.
// `blur`: the estimate when --psf auto made one; `psf_used_mm`: the PSF per grid axis ED used.
void write_run_report(const RunConfig& config, const ResolvedOptions& resolved,
                      const std::vector<double>& scales_mm, const InputMesh& input,
                      const ProtocolResult& result, const CrossingsLeft& crossings,
                      const HolesLeft& holes, const std::optional<BlurEstimate>& blur,
                      const Vec3& psf_used_mm,
                      const std::vector<std::pair<std::string, double>>& timings);

// The report's `parameters` as (key, JSON text) pairs, for the QC page.
std::vector<std::pair<std::string, std::string>> report_parameters_text(
    const RunConfig& config, const ResolvedOptions& resolved, const std::vector<double>& scales_mm);

}  // namespace refine
