#pragma once
// ED: the scale-space edge detector of METHOD.md section 1. Every vertex is tracked from the
// coarse scale sigma_max = D (the region of capture) down to the finest scale along the
// grey-value gradient line through its start position.
//
// Two modes:
//  * Paper: exactly the paper's rule: 5 samples 0.5 sigma apart in a 2 sigma window, the
//    maximum of |grad L| becomes the next window's centre, down to sigma = 1 voxel length.
//    Known to within half a step (0.25 voxel) and pulled toward the centre of curvature.
//  * Accurate (default): the same capture down to the final scale (see final_sigma_voxels),
//    then the gradient maximum is refined to 1e-5 voxel along the line (root of
//    d|grad L|/dt), and shifted by the blur's curvature dislocation (edge_dislocation.cpp),
//    with the isophote curvature read at twice the scale (at the scale itself on tips and
//    ridges where the two readings differ beyond noise) and s^2 = sigma^2 + psf^2 + box^2/12.
//    Optionally a local multiplicative bias correction.
//  After the crossing guard, the vertices it held back search again from their neighbours'
//  new places (edge_detector_retry.cpp).
//
// Anisotropic voxels: "one voxel length" is the largest spacing, so that the sampled
// Gaussian has at least one voxel of standard deviation along every axis; a smaller sigma
// would alias along the coarse axis.
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "refine/mesh/edge_status.h"
#include "refine/ops/blur_estimator.h"
#include "refine/ops/point_spread.h"
#include "refine/ops/wall_fit.h"
#include "refine/ops/wall_probe.h"
#include "refine/volume/gaussian_sampler.h"
#include "refine/volume/volume.h"

namespace refine {

class Mesh;
class InaccuracyCache;
class BlurredMeshModel;

enum class EdgeMode { Paper, Accurate };

// Which side of the mesh is bright. Auto votes with the coarse-scale gradient at the
// vertices against the mesh's outward normals.
enum class Polarity { Auto, BrightInside, DarkInside };

struct EdgeDetectorParams {
  EdgeMode mode = EdgeMode::Accurate;
  // D: the largest distance (mm) between the initial mesh and the true boundary. It is both
  // sigma_max and the half-length of the search line. Typical: 2-5 voxel lengths.
  double max_distance_mm = 0;
  // n of sigma_i = 2^(i/n) voxel lengths; 3 samples scale space finely enough to follow an
  // edge from scale to scale (the paper's choice of logarithmic sampling). Range 1-8.
  int scales_per_octave = 3;
  // Finest scale in voxel lengths; 0 means the mode's default: Paper 1.0; Accurate 1.5
  // times the smallest spacing but at least one voxel length, and at least the PSF's smallest
  // sigma (at most D and the kernels' reach). Range 0.7-4.
  double final_sigma_voxels = 0;
  // The scanner's point-spread function, used by the curvature and bias corrections. Given
  // per grid axis (0 when negligible; each at most 10 voxel lengths), or `automatic`: then
  // estimate_blur() reads it from the image before the first apply(). The library's default
  // is a known PSF of 0; the command line's is automatic.
  PointSpreadFunction psf{false, {0, 0, 0}};
  bool correct_curvature = true;  // Accurate mode only
  // Accurate mode, with the curvature shift: where the shape is not a ball's, its shift beyond
  // first order, from a blurred copy of the placed mesh (edge_detector_shape.cpp).
  bool model_shape = true;
  bool correct_bias = true;    // Accurate mode only: local multiplicative-bias estimate
  bool fit_thin_walls = true;  // Accurate mode only: both edges of a thin wall fitted together
  // Accurate mode: where the local gradient at a vertex points against the object's polarity
  // (inside a thin wall, near its far side) the search runs along the mesh normal and takes
  // only edges of the object's polarity.
  Polarity polarity = Polarity::Auto;
  // Moves that would make triangles cross are held back (see crossing_guard.h); the vertices
  // concerned go part of the way or stay, and the next ED tries again.
  bool prevent_crossings = true;
  // Accurate mode: a vertex that the last ED put on an edge (found, crowded or on a fitted
  // thin wall, not held back) and that is now d from that point starts its capture at the
  // scale of that motion (about 2d, at least the final scale) instead of D: the coarse scales
  // are most of the cost. Where that search finds no maximum it runs again from D. The first
  // ED, and vertices a remesh made or moved, or the last ED left elsewhere (held back, flat,
  // outside, unbracketed, at the capture limit) start from D. False: every ED searches from D,
  // as the paper does.
  bool redetect_at_motion_scale = true;
  int threads = 0;  // 0 = all cores; results do not depend on it
  void validate(double voxel_length_mm) const;
};

// How accurate mode took a gradient maximum to the edge: what the detector's passes over the
// whole mesh (edge_detector_shape.cpp, edge_detector_bias.cpp) need of each vertex.
struct MaximumCorrection {
  Vec3 line;                   // the search line's direction
  double sigma = 0;            // the scale of the maximum
  double curvature_sigma = 0;  // the scale the isophote's curvature was read at
  Vec3 curvature_shift;        // the first-order curvature shift (part of the position)
  bool beyond_ball = false;    // the shape is not a ball's: modelled beyond first order
  // The bias field's log-slope along the normal read here (NaN where none was), or whether
  // the neighbours' is wanted instead; the blur's variance along the normal.
  double bias_log_slope = std::numeric_limits<double>::quiet_NaN();
  bool borrows_bias = false;
  double normal_variance = 0;
};

struct EdgeLocation {
  Vec3 position;
  Vec3 normal;          // unit grey-value gradient direction at the edge (towards bright)
  double strength = 0;  // |grad L| at the finest scale, intensity per mm
  EdgeStatus status = EdgeStatus::Found;
  // Found on an edge from a start at the final scale, without its window (see locate()).
  bool tracked = false;
  MaximumCorrection correction;  // accurate mode, status Found
};

// The detector's first-order curvature shift from the isophote at `reading` (gradient and
// Hessian), for the whole blur covariance `blur` (edge_dislocation.cpp).
Vec3 first_order_curvature_shift(const ScaleSpaceJet& reading, const Mat3& blur);

// Vertices per EdgeStatus (see there), and the moves made.
struct EdgeStatusCounts {
  int found = 0, crowded = 0, flat = 0, outside = 0, unbracketed = 0, capture_limit = 0;
  int thin_wall = 0;
  void add(EdgeStatus s);
};

struct EdgeDetectorStats {
  int vertices = 0;
  EdgeStatusCounts status;
  int held_back = 0;  // moved less than found, so that no triangles cross
  // Held back at first, then no longer: placed by a search from their neighbours' new places,
  // on the edge or, where that edge point lies beyond D, D towards it (edge_status tells).
  int released = 0;
  // Placed vertices (each counted once) that searched again from their own ring's centroid and
  // moved along the edge, so that a held-back neighbour could be placed; a vertex released in
  // one round may give way in the next.
  int gave_way = 0;
  // Vertices whose capture started below D, at the scale of their motion since the last ED, and
  // found a maximum there (the others searched again from D).
  int motion_scale_starts = 0;
  // Of those, the ones that started at the final scale and found their edge without its
  // window, and the ones whose thin-wall probe was not repeated (no wall behind them at the
  // last probe, within half a voxel length).
  int tracked = 0, wall_probes_reused = 0;
  // Vertices shifted beyond first order by a blurred copy of the placed mesh, and vertices
  // given the bias field fitted to their neighbours' readings (edge_detector_shape.cpp,
  // edge_detector_bias.cpp).
  int shape_modelled = 0, bias_borrowed = 0;
  // Of the shape_modelled, those whose remainder the last ED computed, reused.
  int shape_reused = 0;
  double mean_move_mm = 0, max_move_mm = 0;
  // Thin walls: vertices with a second edge close behind, the step's wall density (NaN when
  // too few to estimate it) and the voxel noise SD the guards used.
  int wall_candidates = 0;
  double wall_density = std::numeric_limits<double>::quiet_NaN();
  double noise_sd = 0;
};

class ScaleSpaceEdgeDetector {
 public:
  ScaleSpaceEdgeDetector(const Volume& volume, EdgeDetectorParams params);
  // The thin-wall probe holds a reference to this detector's own sampler.
  ScaleSpaceEdgeDetector(const ScaleSpaceEdgeDetector&) = delete;
  ScaleSpaceEdgeDetector& operator=(const ScaleSpaceEdgeDetector&) = delete;

  // Tracks one point from sigma_max down; `capture_mm` bounds its travel along the line.
  // `bright_side`, if non-zero, is the unit direction in which the object's edge rises
  // (from the mesh normal and the polarity); see EdgeDetectorParams::polarity.
  // `wall`, if given, receives the thin-wall profile behind the edge (null where none).
  // `start_sigma_mm` (0: capture_mm) is the coarsest scale of the capture; the search line
  // stays `capture_mm` long either side. `near_edge`: the start is known to lie next to its
  // edge (a vertex the last ED placed, moved little since): at the final scale it is tracked
  // (see the .cpp) instead of searched with the window.
  EdgeLocation locate(const Vec3& start, double capture_mm, const Vec3& bright_side = {},
                      std::shared_ptr<const WallProfile>* wall = nullptr, double start_sigma_mm = 0,
                      bool near_edge = false) const;
  EdgeLocation locate(const Vec3& start) const { return locate(start, params_.max_distance_mm); }

  // Per vertex: the direction in which the object's edge rises (towards bright), from the
  // outward area-weighted normals and the polarity (voted when Auto). Zero where undefined.
  std::vector<Vec3> bright_sides(const Mesh& mesh) const;

  // `--psf auto`: locates an evenly strided subset of the vertices with no PSF assumed and
  // estimates the blur at those edges (blur_estimator.h); the detector then uses it. Axes
  // where no estimate could be trusted keep a PSF of 0 (see BlurEstimate::warning).
  const BlurEstimate& estimate_blur(const Mesh& mesh);
  // The estimate, once estimate_blur() has run.
  const std::optional<BlurEstimate>& blur_estimate() const { return blur_estimate_; }
  // The PSF in use (mm per grid axis): the given one, or the estimate.
  const Vec3& psf_sigma_mm() const { return psf_sigma_mm_; }

  // The ED operator: moves every vertex onto the edge, and records in the mesh each vertex's
  // status, whether the crossing guard held it back, and the fitted thickness (mm) of a thin
  // wall (NaN where none was fitted); its travel starts again from zero.
  EdgeDetectorStats apply(Mesh& mesh) const;

  // |grad L| (intensity per mm) at the final scale at every vertex, as it is.
  std::vector<double> edge_strengths(const Mesh& mesh) const;

  // METHOD.md section 3 inaccuracy: mean distance (mm) from the triangle centroids to the
  // edge the detector finds from them (searched within one final sigma). With more than
  // `max_triangles` triangles (0: no limit) it is the mean over an evenly strided subset of
  // that many, an estimate whose standard error is about 1/sqrt(max_triangles) of the spread.
  // With a cache, triangles measured by the previous call with the same corners are not
  // measured again (the result is the same).
  double mean_inaccuracy_mm(const Mesh& mesh, std::size_t max_triangles = 0,
                            InaccuracyCache* cache = nullptr) const;

  // The detection scales in mm, coarse to fine.
  std::vector<double> scales_mm(double capture_mm) const;
  double voxel_length_mm() const { return voxel_length_; }
  double final_sigma_mm() const { return final_sigma_; }
  // Every voxel has the same value: there is no edge anywhere.
  bool volume_is_constant() const { return !(flat_threshold_ > 0); }
  const EdgeDetectorParams& params() const { return params_; }

 private:
  // locate() runs these stages in order; each may end the search with a status.
  //  1. capture: from sigma_max down to the final scale, a 2-sigma window follows the
  //     strongest gradient along a line through the start (METHOD.md section 1);
  //  2. polarity (inside capture): the line runs up the local gradient, or along the mesh
  //     normal where that gradient points against the object's polarity;
  //  3. refinement: the gradient maximum to 1e-5 voxel within the final window;
  //  4. correction: the curvature and bias shift from the maximum to the edge, and the
  //     crowding test (another edge close by);
  //  5. capture bound: no move beyond the region of capture.
  struct Capture {
    EdgeStatus status = EdgeStatus::Found;  // Outside or Flat end the search
    Vec3 direction;                         // of the search line, unit
    double centre = 0;                      // the final window's centre along the line (mm)
  };
  Capture capture(const Vec3& start, double capture_mm, double start_sigma_mm,
                  const Vec3& bright_side) const;
  // The search line through `start` from the gradient at `sigma` (returned in `gradient`), or
  // the status that ends the search there (Outside, Flat).
  Capture search_line(const Vec3& start, double sigma, const Vec3& bright_side,
                      Vec3& gradient) const;
  // The coarsest capture scale for vertex v in apply(): see redetect_at_motion_scale.
  double capture_start_mm(const Mesh& mesh, int v) const;
  Vec3 search_direction(const Vec3& gradient_direction, const Vec3& bright_side) const;
  struct Refinement {
    EdgeStatus status = EdgeStatus::Found;  // Unbracketed or CaptureLimit: no maximum
    double at = 0;                          // the maximum along the line (mm)
  };
  Refinement refine_maximum(const Vec3& start, const Capture& c, double capture_mm) const;
  // Stages 1-3 for a start at the final scale, without its window: the line as capture()
  // chooses it and, in `at`, the maximum bracketed within one window step (half a sigma) of
  // the start (none against the polarity, or where there is none). See locate().
  Capture track(const Vec3& start, const Vec3& bright_side, std::optional<double>& at) const;
  // Stages 4-5 and the thin-wall probe, from a capture and (accurate mode) its refinement.
  EdgeLocation finish(const Vec3& start, const Capture& c, const Refinement& r, double capture_mm,
                      std::shared_ptr<const WallProfile>* wall) const;
  // The thin-wall profile behind the edge point p (null where none; walls_.probe), and whether
  // ED probes at all (accurate mode with the wall fit).
  std::shared_ptr<const WallProfile> probe_wall(const Vec3& p) const;
  bool probes_walls() const { return params_.fit_thin_walls && params_.mode == EdgeMode::Accurate; }
  struct Correction {
    double at = 0;  // the maximum, relocated at one voxel length on small or crowded edges
    Vec3 shift;     // from the maximum to the edge
    MaximumCorrection parts;
    bool crowded = false;
  };
  Correction correct(const Vec3& start, const Vec3& dir, double at) const;
  // After the crossing guard: the vertices it held back search again from the centroid of
  // their neighbours' new places and the guard judges those moves, for a few rounds; an edge
  // point beyond D takes the vertex D towards it, and from the second round a held vertex's
  // placed neighbours give way (search again from their own ring's centroid). `mesh`
  // ends at `target`; `start` holds the positions before this ED (the region of capture is
  // measured from there); vertices with a finite `wall_thickness` (placed by a wall fit) are
  // left as they are. Sets `stats.released` (how many are no longer held back) and
  // `stats.gave_way`.
  void retry_held_back(EdgeDetectorStats& stats, Mesh& mesh, const std::vector<Vec3>& start,
                       const std::vector<Vec3>& bright, const std::vector<double>& wall_thickness,
                       std::vector<EdgeLocation>& found, std::vector<Vec3>& target,
                       std::vector<char>& held) const;

  // After the first-order corrections: where a blurred copy of the placed mesh itself puts
  // each gradient maximum (blurred_mesh_model.h), for the shifts of higher order
  // (edge_detector_shape.cpp). `found` are the placed positions, changed in place.
  // Returns how many vertices it moved (and in `reused`, how many of those with the remainder
  // the mesh kept). Keeps each remainder in the mesh, for the next ED.
  int model_curvature_shifts(Mesh& mesh, const std::vector<Vec3>& bright,
                             std::vector<EdgeLocation>& found, int& reused) const;
  // The remainder at one vertex placed at `at` (NaN where the model cannot give it).
  double shape_remainder(const BlurredMeshModel& model, const Vec3& at,
                         const EdgeLocation& e) const;
  // Where the probes could not read the bias field (too curved), the field's gradient fitted
  // to the readings of the neighbours, and its shift (edge_detector_bias.cpp).
  // Returns how many vertices it moved.
  int borrow_bias_fields(const Mesh& mesh, std::vector<EdgeLocation>& found) const;
  double window_truncation(double sigma) const;  // of the capture windows' kernels
  double edge_strength(const Vec3& p, const Vec3& dir, double sigma) const;
  // The root of d|grad L|/dt bracketed within t +- step, or nothing when there is none.
  std::optional<double> refine_along_line(const Vec3& origin, const Vec3& dir, double t,
                                          double step, double sigma) const;
  struct Dislocation {
    Vec3 shift;               // add to the gradient maximum to reach the edge
    MaximumCorrection parts;  // its curvature and bias parts (line and sigma unset)
    double s_times_h = 0;     // blur times curvature: large on very small objects
    bool crowded = false;     // another edge within 2.5 s: the maximum is pushed by it
  };
  Dislocation dislocation_correction(const Vec3& p, double sigma) const;
  // The standard deviation (intensity per mm^2) the voxel noise gives a second derivative
  // at scale sigma_mm.
  double hessian_noise_sd(double sigma_mm) const;
  void use_psf(const Vec3& sigma_mm);
  // The PSF's variance (mm^2) along unit world direction w.
  double psf_variance_along(const Vec3& w) const;

  const Volume& volume_;
  GaussianSampler sampler_;
  EdgeDetectorParams params_;
  double voxel_length_;
  // Beyond 10 % per voxel length a bias field is not smooth and its estimate is not trusted.
  static constexpr double kMaxBiasLogGradientPerVoxel = 0.1;
  // The largest kernel radius (voxels) GaussianSampler evaluates without cutting it.
  static constexpr double kMaxKernelRadius = 120.0;
  double grid_final_sigma_;  // the grid's (or the user's) final scale
  double final_sigma_;       // in use: the grid's, or wider on a scan blurred beyond it
  double flat_threshold_;
  Vec3 psf_sigma_mm_;
  Mat3 intrinsic_blur_;  // PSF plus voxel box, world mm^2 (point_spread.h)
  std::optional<BlurEstimate> blur_estimate_;
  // The walls' density is the scan's, not the mesh's: the first apply() that can estimate it
  // keeps it for the later ones, which then skip the estimate (some 25 joint fits of up to
  // 2000 profiles each: most of an ED's time on an MR head) and place every vertex against
  // the same density. apply() is not called concurrently on one detector.
  mutable std::optional<WallDensityEstimate> wall_density_;
  ThinWallProbe walls_;
};

}  // namespace refine
