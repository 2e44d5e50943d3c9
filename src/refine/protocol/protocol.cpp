#include "refine/protocol/protocol.h"

#include <algorithm>
#include <chrono>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/ops/edge_swap.h"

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
    else
      throw InvalidParameter("--steps: unknown operation '" + tok +
                             "' (use ED, ES, S/SC or SL, comma-separated)");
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
  }
  return "?";
}

void ProtocolParams::validate() const {
  auto fail = [](const std::string& what) { throw InvalidParameter(what); };
  if (!(target_quality > 0 && target_quality < 1))
    fail("--quality must be between 0 and 1 (exclusive); typical 0.8-0.95");
  if (max_cycles < 1 || max_cycles > 1000) fail("max cycles must be 1..1000");
  if (max_smoothing_per_cycle < 1) fail("smoothing steps per cycle must be >= 1");
  if (!(travel_fraction > 0 && travel_fraction <= 1)) fail("travel fraction must be in (0, 1]");
}

namespace {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

class Runner {
 public:
  Runner(const Mesh& initial, const ScaleSpaceEdgeDetector& ed, const ProtocolParams& p,
         const RowCallback& cb)
      : mesh_(initial), ed_(ed), params_(p), on_row_(cb), travel_(initial.positions.size(), 0) {}

  // `targets`: for smoothing, the step's targets when the caller already computed them.
  StepRow apply(Operation op, const std::vector<Vec3>* targets = nullptr) {
    StepRow row;
    row.operation = operation_name(op);
    const Stopwatch watch;
    switch (op) {
      case Operation::EdgeDetection: {
        const auto s = ed_.apply(mesh_);
        row.mean_move_mm = s.mean_move_mm;
        row.max_move_mm = s.max_move_mm;
        std::fill(travel_.begin(), travel_.end(), 0.0);
        break;
      }
      case Operation::EdgeSwap: {
        const auto s = swap_edges(mesh_);
        row.swaps = s.swaps;
        travel_.assign(mesh_.positions.size(), 0.0);  // vertices are unchanged by swaps
        break;
      }
      case Operation::CentroidSmoothing:
      case Operation::LaplacianSmoothing: {
        const auto s = smooth(mesh_, smoothing_params(op), &travel_, targets);
        row.mean_move_mm = s.mean_move_mm;
        row.max_move_mm = s.max_move_mm;
        row.inverted = s.inverted;
        inverted_total_ += s.inverted;
        break;
      }
    }
    row.seconds = watch.seconds();
    double& stage = op == Operation::EdgeDetection ? seconds_.edge_detection
                    : op == Operation::EdgeSwap    ? seconds_.edge_swap
                                                   : seconds_.smoothing;
    stage += row.seconds;
    return record(row);
  }

  StepRow record(StepRow row) {
    const Stopwatch watch;
    const MeshQuality q = measure_quality(mesh_);
    row.vertices = static_cast<int>(mesh_.positions.size());
    row.triangles = static_cast<int>(mesh_.triangles.size());
    row.mean_min_angle_deg = q.min_angle_deg.mean;
    row.mean_q_area = q.q_area.mean;
    row.min_q_area = q.q_area.min;
    row.inaccuracy_mm = ed_.mean_inaccuracy_mm(mesh_, params_.inaccuracy_triangles);
    seconds_.measure += watch.seconds();
    rows_.push_back(row);
    if (on_row_) on_row_(row);
    return row;
  }

  SmoothingParams smoothing_params(Operation op) const {
    SmoothingParams sp;
    sp.kind =
        op == Operation::LaplacianSmoothing ? SmoothingKind::Laplacian : SmoothingKind::Centroid;
    sp.threads = params_.threads;
    return sp;
  }

  // Would a smoothing step to these targets keep every vertex within the region of capture?
  bool smoothing_fits(const std::vector<Vec3>& target) const {
    const double limit = params_.travel_fraction * ed_.params().max_distance_mm;
    for (std::size_t v = 0; v < target.size(); ++v)
      if (travel_[v] + norm(target[v] - mesh_.positions[v]) > limit) return false;
    return true;
  }

  Mesh mesh_;
  const ScaleSpaceEdgeDetector& ed_;
  const ProtocolParams& params_;
  const RowCallback& on_row_;
  std::vector<double> travel_;
  std::vector<StepRow> rows_;
  int inverted_total_ = 0;
  StageSeconds seconds_;
};

}  // namespace

ProtocolResult run_protocol(const Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                            const ProtocolParams& params, const RowCallback& on_row) {
  params.validate();
  ProtocolResult result;
  result.initial_quality = measure_quality(initial);
  Runner run(initial, detector, params, on_row);
  StepRow init;
  init.operation = "initial";
  run.record(init);

  if (!params.explicit_steps.empty()) {
    for (Operation op : params.explicit_steps) run.apply(op);
    result.mesh = run.mesh_;
    result.stop_reason = "explicit step sequence done";
  } else {
    const Operation smoothing = params.smoothing == SmoothingKind::Laplacian
                                    ? Operation::LaplacianSmoothing
                                    : Operation::CentroidSmoothing;
    run.apply(Operation::EdgeDetection);
    StepRow last = run.apply(Operation::EdgeSwap);
    Mesh best = run.mesh_;
    double best_q = last.mean_q_area;
    int cycle = 0;
    while (true) {
      if (last.mean_q_area >= params.target_quality) {
        result.target_reached = true;
        std::ostringstream m;
        m << "target mean q_area " << params.target_quality << " reached after " << cycle
          << " cycle(s)";
        result.stop_reason = m.str();
        break;
      }
      if (cycle >= params.max_cycles) {
        result.stop_reason = "cycle cap of " + std::to_string(params.max_cycles) + " reached";
        break;
      }
      ++cycle;
      int steps = 0;
      double q_before = last.mean_q_area;
      while (steps < params.max_smoothing_per_cycle) {
        const Stopwatch watch;
        const auto targets = smoothing_targets(run.mesh_, run.smoothing_params(smoothing));
        run.seconds_.smoothing += watch.seconds();
        if (!run.smoothing_fits(targets)) break;
        const StepRow s = run.apply(smoothing, &targets);
        ++steps;
        // Smoothing past the target only costs accuracy; past a plateau it only shrinks.
        if (s.mean_q_area >= params.target_quality || s.mean_q_area < q_before + 1e-6) break;
        q_before = s.mean_q_area;
      }
      run.apply(Operation::EdgeDetection);
      const double previous = best_q;
      last = run.apply(Operation::EdgeSwap);
      if (last.mean_q_area > best_q) {
        best_q = last.mean_q_area;
        best = run.mesh_;
      }
      if (last.mean_q_area < params.target_quality &&
          last.mean_q_area < previous + params.min_progress) {
        std::ostringstream m;
        m << "no progress: mean q_area " << last.mean_q_area << " after cycle " << cycle
          << " (best " << best_q << ", target " << params.target_quality
          << "); swaps and smoothing without changing the vertex count have plateaued";
        result.stop_reason = m.str();
        break;
      }
    }
    result.mesh = result.target_reached ? run.mesh_ : best;
  }
  result.rows = run.rows_;
  result.inverted_total = run.inverted_total_;
  result.seconds = run.seconds_;
  result.final_quality = measure_quality(result.mesh);
  if (!params.explicit_steps.empty())
    result.target_reached = result.final_quality.q_area.mean >= params.target_quality;
  return result;
}

}  // namespace refine
