#include "refine/protocol/protocol.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/ops/handle_cut.h"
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
  // How close a row is to the targets: with both met, the smaller of its ratios to them (>= 1);
  // else the mean of the two ratios capped at 1 (< 1), so that a mesh whose smallest angle is
  // stuck still counts its gains in quality.
  double score(const StepRow& r) const {
    const double q = r.mean_q_area / p.target_quality;
    if (!(p.target_min_angle_deg > 0)) return q;
    const double a = r.min_angle_deg / p.target_min_angle_deg;
    if (q >= 1 && a >= 1) return std::min(q, a);
    return 0.5 * (std::min(q, 1.0) + std::min(a, 1.0));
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

// The state the stop rules read, updated at the end of every cycle (after its ED and ES) and
// after every RM step.
struct LoopState {
  int cycle = 0;
  StepRow last;                  // the row after the cycle's final ES
  StepRow best;                  // the best row of those, by Targets::score
  double best_score_before = 0;  // the best score before this cycle
  // The best mean q_area and smallest angle of the cycle-end rows before this cycle: progress
  // in either is progress (the smallest angle of a real mesh moves in jumps).
  double best_q_before = 0, best_angle_before = 0;
  double best_q = 0, best_angle = 0;
  bool remeshing = false;
  bool resolution_settled = false;  // two RM steps in a row changed (almost) nothing
  bool settled_this_cycle = false;  // ... and this cycle's was the second of them
  bool previous_rm_quiet = false;   // the RM step before this cycle's changed (almost) nothing
  bool resolution_moving = false;   // the last RM step changed the vertex count by over 1 %
  bool last_rm_rejected = false;    // the last RM step was undone
  int vertices_after_rm = -1;       // the vertex count the last RM step left (-1: none yet)
  int stalled_cycles = 0;           // cycles in a row that made no progress (made_progress)
};

// A remeshing run has reached its resolution when two RM steps in a row, neither undone, each
// changed the vertex count by at most this fraction. With ED moving vertices between them,
// splits and collapses near the 4/5 and 4/3 thresholds never stop (a CT skull from its
// threshold: 10 % of the vertices per step at a constant count); one quiet step is chance.
constexpr double kSettledChangeFraction = 0.01;
// Remeshing changes the vertex count for a few cycles before it settles; no plateau is called
// before this many cycles.
constexpr int kSettlingCycles = 3;
// A cycle that raises the smallest angle by this much (degrees) has made progress: a tenth of
// a degree, ten times the table's last printed digit, so that rounding noise is no progress.
constexpr double kMinAngleProgressDeg = 0.1;
// A smoothing step that raises the score by less than this has stopped helping. A hundredth
// of the smallest progress a cycle must make (ProtocolParams::min_progress): a step is cut
// only when it gains next to nothing, never while it still adds up to a cycle's progress.
constexpr double kMinSmoothingGain = 1e-6;
// With remeshing and a smallest-angle target, the smallest angle a cycle ends with is a draw:
// RM's splits and collapses and the next ED make a few new needles each cycle and the angle
// repair mends most (ch2 from a threshold, its cycles: 16.5, 14.7, 20.0, 16.0, 18.6, 19.2
// degrees for a target of 20). A plateau is called there after this many cycles in a row
// without progress, elsewhere after one.
constexpr int kAngleDrawCycles = 3;

// The vertex count's change since the last RM step left it: this RM step's splits and
// collapses, and those of the angle repairs in each ED and ES in between (angle_repair.h),
// which RM may undo in part.
int vertex_change(const LoopState& s, const StepRow& rm) {
  return s.vertices_after_rm < 0 ? rm.splits - rm.collapses : rm.vertices - s.vertices_after_rm;
}

// Keeps track of the resolution after an RM step.
void note_rm_step(LoopState& s, const StepRow& rm) {
  const bool moving =
      !rm.rejected && std::abs(vertex_change(s, rm)) > kSettledChangeFraction * rm.vertices;
  const bool quiet = !rm.rejected && !moving;
  s.settled_this_cycle = !s.resolution_settled && quiet && s.previous_rm_quiet;
  s.resolution_settled = s.resolution_settled || s.settled_this_cycle;
  s.previous_rm_quiet = quiet;
  s.last_rm_rejected = rm.rejected;
  s.resolution_moving = moving;
  s.vertices_after_rm = rm.vertices;
}

// The stop rules, each a named function that returns its reason when it holds.

// The resolution rule: without remeshing there is none; with it, the mesh is at the asked
// resolution once two RM steps in a row, neither undone, changed the vertex count by at most
// 1 %. No run succeeds before it holds.
bool resolution_settled(const LoopState& s) {
  return !s.remeshing || s.resolution_settled;
}

std::optional<std::string> targets_met_on_best(const LoopState& s, const Targets& t) {
  if (!t.met(s.best) || !resolution_settled(s)) return std::nullopt;
  std::ostringstream m;
  m << "target " << t.describe() << " reached after " << s.cycle << " cycle(s)";
  return m.str();
}

std::optional<std::string> cycle_limit(const LoopState& s, const ProtocolParams& p,
                                       const Targets& t) {
  if (s.cycle < p.max_cycles) return std::nullopt;
  return "cycle cap of " + std::to_string(p.max_cycles) + " reached: " + t.missed(s.best) +
         (resolution_settled(s) ? "" : "; the resolution never settled");
}

// Did this cycle raise the best score, the best mean q_area or the best smallest angle?
bool made_progress(const LoopState& s, const ProtocolParams& p, const Targets& t) {
  return t.score(s.best) >= s.best_score_before + p.min_progress ||
         s.best_q >= s.best_q_before + p.min_progress ||
         (p.target_min_angle_deg > 0 && s.best_angle >= s.best_angle_before + kMinAngleProgressDeg);
}

// While remeshing has not settled (real anatomy takes several cycles), quality has not had
// its chance; an RM step that had to be undone will not settle it.
bool plateau_may_be_called(const LoopState& s) {
  return !(s.remeshing && (s.cycle <= kSettlingCycles || s.resolution_moving ||
                           (!s.resolution_settled && !s.last_rm_rejected)));
}

std::optional<std::string> plateau(const LoopState& s, const ProtocolParams& p, const Targets& t) {
  if (!plateau_may_be_called(s)) return std::nullopt;
  const int patience = s.remeshing && p.target_min_angle_deg > 0 ? kAngleDrawCycles : 1;
  if (s.stalled_cycles < patience) return std::nullopt;
  std::ostringstream m;
  m << "no progress after cycle " << s.cycle
    << (s.stalled_cycles > 1
            ? " (nor in the " + std::to_string(s.stalled_cycles - 1) + " before it)"
            : "")
    << ": "
    << (t.met(s.best) ? "the resolution has not settled (no two RM steps in a row changed the "
                        "vertex count by at most 1 % without being undone)"
                      : t.missed(s.best))
    << "; swaps and smoothing"
    << (s.remeshing ? " with remeshing" : " without changing the vertex count")
    << " have plateaued";
  return m.str();
}

// The stop rules in the order they are checked, once after the first ED and ES and then at
// the end of every cycle; the first that holds ends the run with its reason.
std::optional<std::string> first_stop_rule(const LoopState& s, const ProtocolParams& p,
                                           const Targets& t) {
  if (auto why = targets_met_on_best(s, t)) return why;
  // A plateau compares a cycle with those before it; in the cycle the resolution settled the
  // choice of the best mesh starts afresh, so there is nothing to compare with.
  if (s.cycle > 0 && !s.settled_this_cycle)
    if (auto why = plateau(s, p, t)) return why;
  return cycle_limit(s, p, t);
}

// Where a plateau may cut thin handles (ProtocolParams::cut_handles_where_needed): is there one
// shorter round than `limit_mm` at a triangle under the target angle?
bool has_handles_to_cut(const Mesh& mesh, const ProtocolParams& p, double limit_mm) {
  const std::vector<char> at = corners_of_triangles_under(mesh, p.target_min_angle_deg);
  return has_thin_handle_to_cut(mesh, limit_mm, &at);
}

}  // namespace

namespace {

ProtocolResult run_from(const Mesh& initial, Mesh* release, const ScaleSpaceEdgeDetector& detector,
                        const ProtocolParams& params, const RowCallback& on_row) {
  params.validate();
  ProtocolResult result;
  result.initial_quality = measure_quality(initial, params.threads);
  result.initial_topology = summarize_topology(initial);
  result.mesh = initial;
  if (release) release->clear();
  StepRunner run(result.mesh, detector, params, on_row);
  StepRow init;
  init.operation = "initial";
  run.record(init);
  const Targets targets{params};

  if (!params.explicit_steps.empty()) {
    for (Operation op : params.explicit_steps) run.apply(op);
    result.stop_reason = "explicit step sequence done";
    // Without a target asked for, the sequence itself is the request: done is success.
    result.target_reached = !params.targets_apply_to_steps || targets.met(run.rows().back());
    if (!result.target_reached) result.stop_reason += ": " + targets.missed(run.rows().back());
  } else {
    // Each cycle: [RM, ES,] smoothing steps while they help, until a vertex's travel since the
    // last ED reaches the region of capture, then ED and ES, so that every cycle ends with the
    // vertices on the edge. Before the first cycle: ED and ES.
    const Operation smoothing = smoothing_operation(params);
    LoopState s;
    s.remeshing = params.target_edge_mm > 0;
    run.apply(Operation::EdgeDetection);
    s.last = s.best = run.apply(Operation::EdgeSwap);
    s.best_q = s.last.mean_q_area;
    s.best_angle = s.last.min_angle_deg;
    // The best mesh seen is copied out of the working mesh only when a cycle is about to change
    // it (a copy of 5M triangles takes a second; a Mesh has no move).
    Mesh best;
    bool best_is_working = true;
    std::optional<std::string> stop;
    // Cutting thin handles where a plateau needs it: armed once, by the first plateau that
    // misses the smallest angle where a handle is there to cut, and from then on every RM step.
    bool may_start_cutting = params.cut_handles_where_needed && s.remeshing &&
                             params.target_min_angle_deg > 0 &&
                             !(params.max_handle_perimeter_mm > 0);
    const double cut_limit_mm = kHandleCutEdges * params.target_edge_mm;
    int stalled_before_cut = -1;  // >= 0: this cycle's RM step is the first to cut
    bool choice_afresh = false;   // ... and it cut
    // The best mesh before the first cut: written if the run misses its targets all the same.
    std::optional<Mesh> before_cut;
    StepRow before_cut_row;
    while (true) {
      if (may_start_cutting && s.cycle > 0 && s.cycle < params.max_cycles &&
          !s.settled_this_cycle && s.best.min_angle_deg < params.target_min_angle_deg &&
          plateau(s, params, targets) && has_handles_to_cut(run.mesh(), params, cut_limit_mm)) {
        run.cut_handles_from_now_on(cut_limit_mm);
        may_start_cutting = false;
        logger()->info(
            "cycle {}: no progress towards min angle {} deg (best {:.4g}); from now on RM "
            "cuts the thin handles at the triangles under it",
            s.cycle, params.target_min_angle_deg, s.best.min_angle_deg);
        stalled_before_cut = s.stalled_cycles;
        s.stalled_cycles = 0;
      }
      if ((stop = first_stop_rule(s, params, targets))) break;
      if (best_is_working) best = run.mesh(), best_is_working = false;
      ++s.cycle;
      s.settled_this_cycle = false;
      s.best_score_before = targets.score(s.best);
      s.best_q_before = s.best_q;
      s.best_angle_before = s.best_angle;
      // Resolution first, so that smoothing works on the triangles that will stay.
      if (s.remeshing) {
        const StepRow rm = run.apply(Operation::Remesh);
        if (stalled_before_cut >= 0 && !rm.rejected) {
          // The first step asked to cut found nothing to cut after its splits: the plateau
          // stands. (An RM step that was undone tries again in the next cycle.)
          if (rm.handles_cut == 0) {
            s.stalled_cycles = stalled_before_cut;
            run.cut_handles_from_now_on(0);
          }
          // The meshes before a cut plateaued, which is why it was made: the choice of the
          // best mesh and the progress rule start afresh from this cycle's end.
          choice_afresh = rm.handles_cut > 0;
          stalled_before_cut = -1;
        }
        if (rm.splits + rm.collapses + rm.handles_cut > 0) run.apply(Operation::EdgeSwap);
        note_rm_step(s, rm);
      }
      double score_before = targets.score(run.rows().back());
      const int max_steps =
          s.remeshing ? params.max_smoothing_per_remesh_cycle : params.max_smoothing_per_cycle;
      for (int steps = 0; steps < max_steps; ++steps) {
        auto step_targets = run.smoothing_targets_for(smoothing);
        // Vertices at the end of their travel budget go only that far; the cycle then ends,
        // so that ED brings them back onto the edge (coarse meshes, whose smoothing moves
        // exceed D, still improve, a budget per cycle).
        const bool at_budget = run.limit_to_capture(step_targets, smoothing) > 0;
        const StepRow row = run.apply(smoothing, &step_targets);
        if (at_budget) break;
        // Smoothing past the targets only costs accuracy; past a plateau it only shrinks.
        const double score = targets.score(row);
        if ((targets.met(row) && resolution_settled(s)) || score < score_before + kMinSmoothingGain)
          break;
        score_before = score;
      }
      run.apply(Operation::EdgeDetection);
      s.last = run.apply(Operation::EdgeSwap);
      if (choice_afresh) {
        before_cut = best;  // copied at this cycle's start, before the cut
        before_cut_row = s.best;
        s.best_q = s.best_angle = 0;  // progress is measured from this cycle's end
      }
      s.best_q = std::max(s.best_q, s.last.mean_q_area);
      s.best_angle = std::max(s.best_angle, s.last.min_angle_deg);
      // With remeshing, the meshes from before the resolution settled are not at the asked
      // resolution: the first cycle end after it starts the choice afresh.
      if (s.settled_this_cycle || choice_afresh || targets.score(s.last) > targets.score(s.best)) {
        s.best = s.last;
        best_is_working = true;
      }
      // Counted only where a plateau may be called: the cycles before do not use up patience.
      s.stalled_cycles = s.settled_this_cycle || choice_afresh || !plateau_may_be_called(s) ||
                                 made_progress(s, params, targets)
                             ? 0
                             : s.stalled_cycles + 1;
      choice_afresh = false;
    }
    result.stop_reason = *stop;
    result.target_reached = targets.met(s.best) && resolution_settled(s);
    // The mesh written is the best seen: every candidate ends with ED and ES.
    if (!best_is_working) result.mesh = best;
    // Cuts change the topology: they are kept only if the run then reaches its targets.
    if (before_cut && !result.target_reached) {
      result.mesh = *before_cut;
      std::ostringstream m;
      m << "; missed with the thin handles cut too, so the best mesh before the cuts is written "
           "(min angle "
        << before_cut_row.min_angle_deg << " deg, mean q_area " << before_cut_row.mean_q_area
        << ")";
      result.stop_reason += m.str();
    }
  }
  result.rows = run.rows();
  result.inverted_total = run.inverted_total();
  result.seconds = run.seconds();
  result.final_quality = measure_quality(result.mesh, params.threads);
  result.final_topology = summarize_topology(result.mesh);
  return result;
}

}  // namespace

ProtocolResult run_protocol(const Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                            const ProtocolParams& params, const RowCallback& on_row) {
  return run_from(initial, nullptr, detector, params, on_row);
}

ProtocolResult run_protocol_releasing_input(Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                                            const ProtocolParams& params,
                                            const RowCallback& on_row) {
  return run_from(initial, &initial, detector, params, on_row);
}

}  // namespace refine
