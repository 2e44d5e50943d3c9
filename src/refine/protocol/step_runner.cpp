#include "refine/protocol/step_runner.h"

#include <algorithm>
#include <chrono>

#include "refine/core/log.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/ops/angle_repair.h"
#include "refine/ops/edge_swap.h"
#include "refine/ops/remesh.h"

namespace refine {
namespace {

class Stopwatch {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace

StepRunner::StepRunner(Mesh& mesh, const ScaleSpaceEdgeDetector& ed, const ProtocolParams& p,
                       const RowCallback& on_row)
    : mesh_(mesh), ed_(ed), params_(p), on_row_(on_row) {}

StepRow StepRunner::apply(Operation op, const std::vector<Vec3>* targets) {
  StepRow row;
  row.operation = operation_name(op);
  const Stopwatch watch;
  // Set again where ED ends: a step that throws leaves it false.
  const bool after_detection = after_detection_;
  after_detection_ = false;
  double* stage = &seconds_.smoothing;
  switch (op) {
    case Operation::EdgeDetection: {
      ed_start_ = mesh_.positions();
      const auto s = ed_.apply(mesh_);
      if (repairs_angles()) repair_angles("ED", row);
      after_detection_ = true;
      row.wall_candidates = s.wall_candidates;
      row.wall_density = s.wall_density;
      row.mean_move_mm = s.mean_move_mm;
      row.max_move_mm = s.max_move_mm;
      row.held_back = s.held_back;
      row.released = s.released;
      row.gave_way = s.gave_way;
      row.motion_scale_starts = s.motion_scale_starts;
      row.shape_modelled = s.shape_modelled;
      row.bias_borrowed = s.bias_borrowed;
      row.edge_status = s.status;
      stage = &seconds_.edge_detection;
      break;
    }
    case Operation::EdgeSwap: {
      EdgeSwapParams sp;
      sp.min_angle_deg = params_.target_min_angle_deg;
      row.swaps = swap_edges(mesh_, sp).swaps;
      // The swaps after ED turn some of what the repair left into what it can mend, and its
      // changes open new swaps: a few more rounds of both, while they help (ch2 from a
      // threshold: 3-10 triangles under 20 degrees after the swaps, 1-6 after these rounds).
      if (after_detection && repairs_angles())
        for (int round = 0; round < kRepairRoundsAfterSwaps; ++round) {
          const AngleRepairStats r = repair_angles("ES", row);
          if (r.undone || !(r.below_after < r.below_before)) break;
          row.swaps += swap_edges(mesh_, sp).swaps;
        }
      stage = &seconds_.edge_swap;
      break;
    }
    case Operation::Remesh: {
      RemeshParams rp;
      rp.target_edge_mm = params_.target_edge_mm;
      rp.max_deviation_mm = params_.max_deviation_mm;
      rp.max_handle_perimeter_mm = params_.max_handle_perimeter_mm;
      if (cut_request_mm_ > 0 && !(rp.max_handle_perimeter_mm > 0)) {
        rp.max_handle_perimeter_mm = cut_request_mm_;
        rp.cut_handles_at_angles_under_deg = params_.target_min_angle_deg;
      }
      // The collapse guards are local; a collapse can still make a triangle cut a nearby
      // sheet (a thin wall, a close neighbour). Such a step is undone as a whole.
      Mesh before = mesh_;
      const auto s = remesh_resolution(mesh_, rp);
      if (undo_if_crossing_more(before)) {
        row.rejected = true;
      } else {
        row.splits = s.splits;
        row.collapses = s.collapses;
        row.handles_cut = s.handles_cut;
        if (s.handles_cut > 0)
          logger()->info(
              "RM: {} thin handle(s) cut (loops under {:.3g} mm{})", s.handles_cut,
              rp.max_handle_perimeter_mm,
              rp.cut_handles_at_angles_under_deg > 0 ? " at triangles under the target angle" : "");
      }
      stage = &seconds_.remesh;
      break;
    }
    case Operation::CentroidSmoothing:
    case Operation::LaplacianSmoothing:
    case Operation::TangentialSmoothing: {
      const std::vector<Vec3> before = mesh_.positions();
      const auto s = smooth(mesh_, smoothing_params(op), nullptr, targets);
      const std::vector<double> off = off_surface(before, mesh_.positions(), op);
      for (std::size_t v = 0; v < off.size(); ++v)
        mesh_.travel_mm(VertexHandle(static_cast<int>(v))) += off[v];
      row.mean_move_mm = s.mean_move_mm;
      row.max_move_mm = s.max_move_mm;
      row.inverted = s.inverted;
      row.held_back = s.held_back;
      inverted_total_ += s.inverted;
      break;
    }
  }
  row.seconds = watch.seconds();
  *stage += row.seconds;
  return record(row);
}

bool StepRunner::repairs_angles() const {
  return params_.target_edge_mm > 0 && params_.target_min_angle_deg > 0;
}

// The angle repair after ED (angle_repair.h). Its crossing checks are local, like RM's
// collapse guards, so it is undone as a whole like an RM step.
AngleRepairStats StepRunner::repair_angles(const char* after, StepRow& row) {
  const Stopwatch watch;
  AngleRepairParams ap;
  ap.min_angle_deg = params_.target_min_angle_deg;
  ap.target_edge_mm = params_.target_edge_mm;
  ap.prevent_crossings = ed_.params().prevent_crossings;
  const AngleRepairNeed need = angle_repair_need(mesh_, ap);
  if (!need.mend) {  // nothing to mend, or a poor mesh left to the protocol: no copies
    AngleRepairStats r;
    r.below_before = r.below_after = need.below;
    logger()->debug("angle repair after {}: {} triangles under {} deg, none mended", after,
                    need.below, ap.min_angle_deg);
    return r;
  }
  Mesh before = mesh_;
  const std::vector<Vec3> start_before = ed_start_;
  AngleRepairStats r = repair_small_angles(mesh_, ed_, ed_start_, ap);
  // Most EDs leave nothing to mend: then no crossings are counted.
  r.undone =
      ap.prevent_crossings && r.splits + r.collapses + r.moves > 0 && undo_if_crossing_more(before);
  if (r.undone) {
    ed_start_ = start_before;
    r.below_after = r.below_before;
  } else {
    row.angle_repair_splits += r.splits;
    row.angle_repair_collapses += r.collapses;
    row.angle_repair_moves += r.moves;
  }
  logger()->debug(
      "angle repair after {}: {} triangles under {} deg -> {} ({} splits, {} collapses, {} "
      "moves ({} unfolding){}, {:.2f} s); left by what refused their corners' moves: {} must stay, "
      "{} would "
      "cross, {} beyond D, {} off the edge, {} no better place",
      after, r.below_before, ap.min_angle_deg, r.below_after, r.splits, r.collapses, r.moves,
      r.unfolds, r.undone ? ", undone: the mesh crossed itself more" : "", watch.seconds(),
      r.left_pinned, r.left_crossing, r.left_capture, r.left_off_edge, r.left_no_gain);
  return r;
}

bool StepRunner::undo_if_crossing_more(Mesh& before) {
  // Counted where the step changed the mesh: two whole-mesh counts took 1 s per repair on the
  // 512^3 bench, for a handful of changed triangles.
  if (crossings_added(before.to_soup(), mesh_.to_soup()) <= 0) return false;
  mesh_ = std::move(before);
  return true;
}

StepRow StepRunner::record(StepRow row) {
  const Stopwatch watch;
  const RowQuality q = measure_row_quality(mesh_, params_.threads);
  row.vertices = static_cast<int>(mesh_.n_vertices());
  row.triangles = static_cast<int>(mesh_.n_faces());
  row.mean_min_angle_deg = q.mean_min_angle_deg;
  row.min_angle_deg = q.min_angle_deg;
  row.mean_q_area = q.mean_q_area;
  row.min_q_area = q.min_q_area;
  row.mean_edge_mm = q.mean_edge_mm;
  row.inaccuracy_mm =
      ed_.mean_inaccuracy_mm(mesh_, params_.inaccuracy_triangles, &inaccuracy_cache_);
  seconds_.measure += watch.seconds();
  rows_.push_back(row);
  if (on_row_) on_row_(row);
  return row;
}

SmoothingParams StepRunner::smoothing_params(Operation op) const {
  SmoothingParams sp;
  sp.kind = op == Operation::LaplacianSmoothing    ? SmoothingKind::Laplacian
            : op == Operation::TangentialSmoothing ? SmoothingKind::Tangential
                                                   : SmoothingKind::Centroid;
  sp.threads = params_.threads;
  return sp;
}

std::vector<Vec3> StepRunner::smoothing_targets_for(Operation op) {
  const Stopwatch watch;
  auto targets = smoothing_targets(mesh_, smoothing_params(op));
  seconds_.smoothing += watch.seconds();
  return targets;
}

std::vector<double> StepRunner::off_surface(const std::vector<Vec3>& from,
                                            const std::vector<Vec3>& to, Operation op) const {
  std::vector<double> off(from.size(), 0.0);
  if (op != Operation::TangentialSmoothing) {
    for (std::size_t v = 0; v < off.size(); ++v) off[v] = norm(to[v] - from[v]);
    return off;
  }
  // S_T moves in the tangent plane: the vertex leaves the surface by the move's normal part
  // plus the sagitta of its tangential part, t^2 kappa / 2, kappa the largest normal curvature
  // along the vertex's edges (how fast the normal turns per unit length).
  const std::vector<Vec3> normal = vertex_normals(mesh_, from.data());
  std::vector<double> kappa(from.size(), 0.0);
  for (const EdgeHandle e : mesh_.edges()) {
    const HalfedgeHandle h = mesh_.halfedge_handle(e, 0);
    const int a = mesh_.from_vertex_handle(h).idx(), b = mesh_.to_vertex_handle(h).idx();
    const Vec3 d = from[b] - from[a];
    const double l2 = dot(d, d);
    if (!(l2 > 0)) continue;
    const double k = std::abs(dot(normal[b] - normal[a], d)) / l2;
    kappa[a] = std::max(kappa[a], k);
    kappa[b] = std::max(kappa[b], k);
  }
  for (std::size_t v = 0; v < off.size(); ++v) {
    const Vec3 move = to[v] - from[v];
    const double along = std::abs(dot(move, normal[v]));
    const double tangential2 = std::max(0.0, dot(move, move) - along * along);
    off[v] = std::min(norm(move), along + 0.5 * tangential2 * kappa[v]);
  }
  return off;
}

int StepRunner::limit_to_capture(std::vector<Vec3>& target, Operation op) const {
  const double limit = params_.travel_fraction * ed_.params().max_distance_mm;
  const std::vector<double> off = off_surface(mesh_.positions(), target, op);
  int limited = 0;
  for (std::size_t v = 0; v < target.size(); ++v) {
    const double left = std::max(0.0, limit - mesh_.travel_mm(VertexHandle(static_cast<int>(v))));
    // off(f move) <= f off(move) for f <= 1 (the sagitta grows like f^2): a safe shortening.
    if (off[v] > left) {
      const Vec3& p = mesh_.position(v);
      target[v] = p + (target[v] - p) * (left / off[v]);
      ++limited;
    }
  }
  return limited;
}

}  // namespace refine
