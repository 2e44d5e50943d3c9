#pragma once
// Applies one operator at a time to the protocol's working mesh and records the row of the
// step table after it (quality, inaccuracy, timings), tracking how far each vertex has
// travelled since the last edge detection.
#include <vector>

#include "refine/ops/angle_repair.h"
#include "refine/ops/inaccuracy_cache.h"
#include "refine/protocol/protocol.h"

namespace refine {

class StepRunner {
 public:
  // Works on `mesh` itself (the caller's copy of the initial mesh: no copy to take at the end),
  // which must outlive the runner.
  StepRunner(Mesh& mesh, const ScaleSpaceEdgeDetector& ed, const ProtocolParams& p,
             const RowCallback& on_row);

  // `targets`: for smoothing, the step's targets when the caller already computed them.
  StepRow apply(Operation op, const std::vector<Vec3>* targets = nullptr);
  // Measures the mesh as it is and appends the row.
  StepRow record(StepRow row);

  SmoothingParams smoothing_params(Operation op) const;
  // The targets of one smoothing step (timed as smoothing).
  std::vector<Vec3> smoothing_targets_for(Operation op);
  // Shortens the moves of the vertices whose travel since the last ED would exceed the region
  // of capture (beyond it the next ED could not find the edge again) to end at that limit.
  // Returns how many were shortened.
  int limit_to_capture(std::vector<Vec3>& target, Operation op) const;

  // From now on RM steps also cut the thin handles with a corner on a triangle under the
  // target angle (ProtocolParams::cut_handles_where_needed), the loops shorter than
  // `perimeter_mm` (0: no longer).
  void cut_handles_from_now_on(double perimeter_mm) { cut_request_mm_ = perimeter_mm; }

  // The working mesh; its vertices carry the state of the last ED and their travel since.
  const Mesh& mesh() const { return mesh_; }
  const std::vector<StepRow>& rows() const { return rows_; }
  int inverted_total() const { return inverted_total_; }
  const StageSeconds& seconds() const { return seconds_; }

 private:
  // With remeshing and a smallest-angle target, after ED and after the swaps that follow it:
  // the angle repair (angle_repair.h), counted in that step's row. `after`: the step's name,
  // for the log.
  bool repairs_angles() const;
  AngleRepairStats repair_angles(const char* after, StepRow& row);
  // Local crossing checks (RM's collapse guards, the angle repair's) cannot see every pair: if
  // the mesh now crosses itself more than `before` did, it becomes `before` again (true).
  bool undo_if_crossing_more(Mesh& before);
  // How far each move from `from` to `to` takes a vertex off the edge surface (see .cpp).
  std::vector<double> off_surface(const std::vector<Vec3>& from, const std::vector<Vec3>& to,
                                  Operation op) const;
  // Rounds of the angle repair and swaps in the ES step after an ED.
  static constexpr int kRepairRoundsAfterSwaps = 3;
  Mesh& mesh_;
  // Where the last ED started each vertex (by vertex number, kept through the angle repair's
  // collapses): no later move in that cycle's ED and ES takes a vertex farther than D from it.
  std::vector<Vec3> ed_start_;
  bool after_detection_ = false;  // the last step was ED
  double cut_request_mm_ = 0;     // see cut_handles_from_now_on
  const ScaleSpaceEdgeDetector& ed_;
  const ProtocolParams& params_;
  const RowCallback& on_row_;
  std::vector<StepRow> rows_;
  int inverted_total_ = 0;
  StageSeconds seconds_;
  InaccuracyCache inaccuracy_cache_;  // rows after ES and RM re-measure changed triangles only
};

}  // namespace refine
