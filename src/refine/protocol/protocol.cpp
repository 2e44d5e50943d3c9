#include "refine/protocol/protocol.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/protocol/step_runner.h"

namespace refine {

std::vector<Operation> parse_steps(const std::string& text) {
  std::vector<Operation> ops;
  std::stringstream in(text);
  std::string tok;
  while (std::getline(in, tok, ',')) {
    std::string t;
    for (char c : tok)
      if (!std::isspace(static_cast<unsigned char>(c))) t += static_cast<char>(std::toupper(c));
    if (t == "ED")
      ops.push_back(Operation::EdgeDetection);
    else if (t == "ES")
      ops.push_back(Operation::EdgeSwap);
    else if (t == "S" || t == "SC")
      ops.push_back(Operation::CentroidSmoothing);
    else if (t == "SL")
      ops.push_back(Operation::LaplacianSmoothing);
    else if (t == "ST")
      ops.push_back(Operation::TangentialSmoothing);
    else if (t == "RM")
      ops.push_back(Operation::Remesh);
    else
      throw InvalidParameter("--steps: unknown operation '" + tok +
                             "' (use ED, ES, S/SC, SL, ST or RM, comma-separated)");
  }
  if (ops.empty()) throw InvalidParameter("--steps: empty sequence");
  return ops;
}

std::string operation_name(Operation op) {
  switch (op) {
    case Operation::EdgeDetection:
      return "ED";
    case Operation::EdgeSwap:
      return "ES";
    case Operation::CentroidSmoothing:
      return "S_C";
    case Operation::LaplacianSmoothing:
      return "S_L";
    case Operation::TangentialSmoothing:
      return "S_T";
    case Operation::Remesh:
      return "RM";
  }
  return "?";
}

void ProtocolParams::validate() const {
  auto fail = [](const std::string& what) { throw InvalidParameter(what); };
  if (!(target_quality > 0 && target_quality < 1))
    fail("--quality must be between 0 and 1 (exclusive); typical 0.8-0.95");
  if (max_cycles < 1 || max_cycles > 1000) fail("max cycles must be 1..1000");
  if (max_smoothing_per_cycle < 1 || max_smoothing_per_remesh_cycle < 1)
    fail("smoothing steps per cycle must be >= 1");
  if (!(travel_fraction > 0 && travel_fraction <= 1)) fail("travel fraction must be in (0, 1]");
  if (!(target_min_angle_deg >= 0 && target_min_angle_deg < 60))
    fail("--min-angle must be between 0 and 60 degrees (exclusive); typical 20-30");
  if (!(target_edge_mm >= 0) || !std::isfinite(target_edge_mm))
    fail("--edge-length must be a positive length in mm");
  if (!(max_deviation_mm >= 0) || !std::isfinite(max_deviation_mm))
    fail("--max-deviation must be a positive length in mm");
}

namespace {

struct Targets {
  const ProtocolParams& p;
  bool quality(const StepRow& r) const { return r.mean_q_area >= p.target_quality; }
  bool angle(const StepRow& r) const { return r.min_angle_deg >= p.target_min_angle_deg; }
  bool met(const StepRow& r) const { return quality(r) && angle(r); }
  // How close a row is to the targets: the smaller of its ratios to them.
  double score(const StepRow& r) const {
    double s = r.mean_q_area / p.target_quality;
    if (p.target_min_angle_deg > 0) s = std::min(s, r.min_angle_deg / p.target_min_angle_deg);
    return s;
  }
  std::string describe() const {
    std::ostringstream m;
    m << "mean q_area " << p.target_quality;
    if (p.target_min_angle_deg > 0) m << " and min angle " << p.target_min_angle_deg << " deg";
    return m.str();
  }
  std::string missed(const StepRow& r) const {
    std::ostringstream m;
    if (!quality(r)) m << "mean q_area " << r.mean_q_area << " < " << p.target_quality;
    if (!angle(r))
      m << (quality(r) ? "" : ", ") << "min angle " << r.min_angle_deg << " < "
        << p.target_min_angle_deg << " deg";
    return m.str();
  }
};

Operation smoothing_operation(const ProtocolParams& p) {
  switch (p.smoothing) {
    case SmoothingKind::Laplacian:
      return Operation::LaplacianSmoothing;
    case SmoothingKind::Tangential:
      return Operation::TangentialSmoothing;
    case SmoothingKind::Centroid:
      break;
  }
  return Operation::CentroidSmoothing;
}

}  // namespace

ProtocolResult run_protocol(const Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                            const ProtocolParams& params, const RowCallback& on_row) {
  params.validate();
  ProtocolResult result;
  result.initial_quality = measure_quality(initial);
  result.initial_topology = summarize_topology(initial);
  StepRunner run(initial, detector, params, on_row);
  StepRow init;
  init.operation = "initial";
  run.record(init);
  const Targets targets{params};

  if (!params.explicit_steps.empty()) {
    for (Operation op : params.explicit_steps) run.apply(op);
    result.mesh = run.mesh();
    result.stop_reason = "explicit step sequence done";
    result.target_reached = targets.met(run.rows().back());
  } else {
    const Operation smoothing = smoothing_operation(params);
    const bool remeshing = params.target_edge_mm > 0;
    run.apply(Operation::EdgeDetection);
    StepRow last = run.apply(Operation::EdgeSwap);
    Mesh best = run.mesh();
    double best_score = targets.score(last);
    int cycle = 0;
    // With remeshing the vertex count must settle too: an RM step that changes it by at most
    // 1 % says the resolution has reached its target (a few edges near the thresholds keep
    // being split and collapsed in turn; that is not a change of resolution).
    bool resolution_settled = !remeshing;
    while (true) {
      if (targets.met(last) && resolution_settled) {
        result.target_reached = true;
        std::ostringstream m;
        m << "target " << targets.describe() << " reached after " << cycle << " cycle(s)";
        result.stop_reason = m.str();
        break;
      }
      if (cycle >= params.max_cycles) {
        result.stop_reason = "cycle cap of " + std::to_string(params.max_cycles) +
                             " reached: " + targets.missed(last);
        break;
      }
      ++cycle;
      // Resolution first, so that smoothing works on the triangles that will stay.
      if (remeshing) {
        const StepRow rm = run.apply(Operation::Remesh);
        if (rm.splits + rm.collapses > 0) run.apply(Operation::EdgeSwap);
        resolution_settled = std::abs(rm.splits - rm.collapses) <= 0.01 * rm.vertices;
      }
      int steps = 0;
      double score_before = targets.score(run.rows().back());
      const int max_steps =
          remeshing ? params.max_smoothing_per_remesh_cycle : params.max_smoothing_per_cycle;
      while (steps < max_steps) {
        const auto step_targets = run.smoothing_targets_for(smoothing);
        if (!run.smoothing_fits(step_targets)) break;
        const StepRow s = run.apply(smoothing, &step_targets);
        ++steps;
        // Smoothing past the targets only costs accuracy; past a plateau it only shrinks.
        const double score = targets.score(s);
        if ((targets.met(s) && resolution_settled) || score < score_before + 1e-6) break;
        score_before = score;
      }
      run.apply(Operation::EdgeDetection);
      const double previous = best_score;
      last = run.apply(Operation::EdgeSwap);
      const double score = targets.score(last);
      if (score > best_score) {
        best_score = score;
        best = run.mesh();
      }
      // Remeshing changes the vertex count for a few cycles before it settles; give it
      // those cycles before calling a plateau.
      const bool settling = remeshing && cycle <= 3;
      if (!(targets.met(last) && resolution_settled) && !settling &&
          score < previous + params.min_progress) {
        std::ostringstream m;
        m << "no progress after cycle " << cycle << ": "
          << (targets.met(last) ? "the vertex count is still changing by over 1 % per cycle"
                                : targets.missed(last))
          << "; swaps and smoothing"
          << (remeshing ? " with remeshing" : " without changing the vertex count")
          << " have plateaued";
        result.stop_reason = m.str();
        break;
      }
    }
    result.mesh = result.target_reached ? run.mesh() : best;
  }
  result.rows = run.rows();
  result.inverted_total = run.inverted_total();
  result.seconds = run.seconds();
  result.final_quality = measure_quality(result.mesh);
  result.final_topology = summarize_topology(result.mesh);
  return result;
}

}  // namespace refine
