#pragma once
// The ED/ES/S protocol of METHOD.md section 4, and explicit step sequences. The only module
// that sequences operators; it decides from what they return.
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/mesh/topology.h"
#include "refine/ops/edge_detector.h"
#include "refine/ops/smoothing.h"
#include "refine/quality/quality.h"

namespace refine {

enum class Operation {
  EdgeDetection,
  EdgeSwap,
  CentroidSmoothing,
  LaplacianSmoothing,
  TangentialSmoothing,
  Remesh,
};

// "ED", "ES", "S" or "SC" (centroid), "SL" (Laplacian), "ST" (tangential), "RM" (split and
// collapse to the target edge length); throws InvalidParameter otherwise.
std::vector<Operation> parse_steps(const std::string& comma_separated);
std::string operation_name(Operation op);

// Cutting thin handles where a plateau needs it (ProtocolParams::cut_handles_where_needed): a
// tube of three edges around is cut if it is shorter than this many target edges (three edges
// of the target length could go round it otherwise).
constexpr double kHandleCutEdges = 3;

struct ProtocolParams {
  // Mean q_area to reach, 0-1; 0.8 is what the paper's sphere reaches in its first cycle.
  double target_quality = 0.8;
  // Smallest angle (degrees) every triangle must reach as well; 0: no angle target.
  double target_min_angle_deg = 0;
  // > 0: resolution control. Each cycle starts with RM (splits above 4/3 and collapses below
  // 4/5 of this length, mm) and ES; 0: the paper's protocol at a fixed vertex count.
  double target_edge_mm = 0;
  // With remeshing, > 0: adaptive sizing, edges shorter where the surface bends so that no
  // edge is farther than this (mm) from the surface (see RemeshParams::max_deviation_mm).
  double max_deviation_mm = 0;
  // With remeshing, thin handles (handle_cut.h). > 0: every RM step cuts the tubes whose loop
  // of three edges is shorter than this (mm). Else, with `cut_handles_where_needed` and a
  // smallest-angle target, the first plateau that misses it (where a handle is there to cut)
  // makes every later RM step cut the loops shorter than kHandleCutEdges target edges with a
  // corner on a triangle under the target angle; the run goes on from there, the choice of
  // the best mesh afresh from the first cut. A run that misses its targets all the same
  // writes the best mesh from before the cuts.
  double max_handle_perimeter_mm = 0;
  bool cut_handles_where_needed = true;
  // Whether any rule may cut a handle (--cut-handles auto or MM; not off).
  bool may_cut_handles() const { return cut_handles_where_needed || max_handle_perimeter_mm > 0; }
  // ED/ES/S cycles before giving up: a guard against a run that gains a little per cycle for
  // ever, not a tuning (the plateau rule ends runs that gain nothing).
  int max_cycles = 30;
  // Smoothing steps in a cycle: a guard too; a cycle ends earlier at the travel budget or when
  // a step stops raising the score.
  int max_smoothing_per_cycle = 25;
  // With remeshing: few smoothing steps between resolution changes (Botsch and Kobbelt use
  // one); every row is measured, and most of a run's time would be measuring otherwise.
  int max_smoothing_per_remesh_cycle = 5;
  // A cycle stops smoothing once a vertex's travel since the last ED would exceed this
  // fraction of D: beyond D the next ED could not find the edge again.
  double travel_fraction = 1.0;
  // A cycle must raise mean q_area by at least this much, or the protocol has plateaued: one
  // unit of the last digit the table prints (mean q to 4 decimals).
  double min_progress = 1e-4;
  SmoothingKind smoothing = SmoothingKind::Centroid;
  // Each row's inaccuracy is estimated on at most this many evenly strided triangles (0: all):
  // the full measure costs about one ED step per row; 5000 give a standard error of about
  // 1.4 % of the spread of the distances. Nothing in the protocol decides from it.
  std::size_t inaccuracy_triangles = 5000;
  std::vector<Operation> explicit_steps;  // non-empty: run exactly these instead
  // With explicit steps: judge the last row by the targets (the user asked for one); else an
  // explicit sequence that ran is a success.
  bool targets_apply_to_steps = false;
  int threads = 0;
  void validate() const;
};

// One row of the paper's table 1.
struct StepRow {
  std::string operation;
  int vertices = 0, triangles = 0;
  double mean_min_angle_deg = 0, min_angle_deg = 0, mean_q_area = 0, min_q_area = 0;
  double mean_edge_mm = 0;
  double inaccuracy_mm = 0;
  int swaps = 0, splits = 0, collapses = 0, handles_cut = 0;
  bool rejected = false;  // RM only: the step made triangles cross and was undone
  double mean_move_mm = 0, max_move_mm = 0;
  int inverted = 0;
  // Vertices whose move was held back so that no triangles cross (ED and smoothing).
  int held_back = 0;
  EdgeStatusCounts edge_status;  // ED only
  // ED only: vertices with a thin wall behind, and the wall density fitted (NaN: none).
  int wall_candidates = 0;
  // ED only: vertices held back at first, then no longer (placed by a search from their ring),
  // and placed vertices that moved along the edge to make room for a held neighbour.
  int released = 0, gave_way = 0;
  // ED only: vertices whose capture started at the scale of their motion, below D.
  int motion_scale_starts = 0;
  // ED only: vertices shifted beyond first order by the blurred mesh (edge_detector_shape.cpp),
  // and vertices given their neighbours' bias field (edge_detector_bias.cpp).
  int shape_modelled = 0, bias_borrowed = 0;
  // ED, and the ES right after it, with remeshing and a smallest-angle target: the angle
  // repair in that step (angle_repair.h), its splits, collapses and moves.
  int angle_repair_splits = 0, angle_repair_collapses = 0, angle_repair_moves = 0;
  double wall_density = std::numeric_limits<double>::quiet_NaN();
  double seconds = 0;  // wall time of the operation itself, without the row's measurements
};

// Wall time per stage over a whole run; `measure` is the per-row quality and inaccuracy.
struct StageSeconds {
  double edge_detection = 0, edge_swap = 0, smoothing = 0, remesh = 0, measure = 0;
};

struct ProtocolResult {
  // The final mesh, or the best one seen when the target was not reached, with the state
  // of its last ED (status, held-back flags, wall thickness) per vertex.
  Mesh mesh;
  std::vector<StepRow> rows;
  MeshQuality initial_quality, final_quality;
  TopologySummary initial_topology, final_topology;
  bool target_reached = false;
  std::string stop_reason;
  int inverted_total = 0;
  StageSeconds seconds;
};

using RowCallback = std::function<void(const StepRow&)>;

ProtocolResult run_protocol(const Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                            const ProtocolParams& params, const RowCallback& on_row = {});
// The same, emptying `initial` (OpenMesh's clear(), which frees its storage) once the result
// holds its copy: a caller done with the input mesh then holds one mesh fewer through the
// steps (about 0.5 GB at 5M triangles; a Mesh has no move to hand it over).
ProtocolResult run_protocol_releasing_input(Mesh& initial, const ScaleSpaceEdgeDetector& detector,
                                            const ProtocolParams& params,
                                            const RowCallback& on_row = {});

}  // namespace refine
