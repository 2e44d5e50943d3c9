#include "refine/ops/edge_detector.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/core/parallel.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/inaccuracy_cache.h"
#include "refine/ops/wall_fit.h"
#include "refine/volume/noise_estimate.h"

namespace refine {
namespace {

// Kernels truncated at 3 sigma (0.3 % of the mass) on the capture scales above the final
// one: they choose a window, never the position. Halves their cost ((6 sigma)^3 taps against
// (8 sigma)^3). The final window keeps 4 sigma: the root is bracketed by the samples either
// side of its winner, and a 3-sigma winner one sample off changes that bracket (with it, CGAL's
// skull from its threshold plateaued at a min angle of 17.6 instead of 20.2 degrees). The
// final localisation and the curvature estimate keep 4 sigma;
// at 3 sigma the curvature shift moved the clean sphere's signed error from -0.0001 to
// +0.0022 voxel and R = 12 from 0.0024 to 0.0057.
constexpr double kCoarseTruncation = 3.0;
// A vertex d from where the last ED put it is within d of that edge point, but along its search
// line (the local gradient, up to 60 degrees off the direction to that point) the edge can lie
// up to 2d away: the capture starts at the largest scale of the ladder below 2d, whose window
// (+-sigma) reaches past d.
constexpr double kMotionScaleMargin = 2.0;
// A vertex that starts at the final scale within this many voxel lengths of where the last
// probe found no thin wall behind it, and is tracked, is not probed again: the probe's line
// moved by about the scan's step, and on the 512^3 bench its nine samples were a fifth of such
// a vertex's.
constexpr double kWallClearReuseVoxels = 0.5;

}  // namespace

void EdgeDetectorParams::validate(double voxel_length_mm) const {
  auto fail = [](const std::string& field, double value, const std::string& range) {
    std::ostringstream m;
    m << field << " is " << value << "; allowed: " << range;
    throw InvalidParameter(m.str());
  };
  if (!(max_distance_mm > 0) || !std::isfinite(max_distance_mm) ||
      max_distance_mm > 100 * voxel_length_mm)
    fail("max distance (mm)", max_distance_mm, "> 0 and at most 100 voxel lengths");
  if (scales_per_octave < 1 || scales_per_octave > 8)
    fail("scales per octave", scales_per_octave, "1 to 8");
  if (final_sigma_voxels != 0 && !(final_sigma_voxels >= 0.7 && final_sigma_voxels <= 4))
    fail("final sigma (voxel lengths)", final_sigma_voxels, "0 (mode default) or 0.7 to 4");
  for (int i = 0; i < 3; ++i)
    if (!psf.automatic && (!(psf.sigma_mm[i] >= 0) || psf.sigma_mm[i] > 10 * voxel_length_mm))
      fail("--psf: the PSF sigma (mm)", psf.sigma_mm[i], "0 to 10 voxel lengths");
}

ScaleSpaceEdgeDetector::ScaleSpaceEdgeDetector(const Volume& volume, EdgeDetectorParams params)
    : volume_(volume),
      sampler_(volume),
      params_(params),
      voxel_length_(volume.max_spacing()),
      walls_(sampler_, volume.max_spacing(), estimate_noise_sd(volume)) {
  params_.validate(voxel_length_);
  if (params_.final_sigma_voxels != 0) {
    grid_final_sigma_ = params_.final_sigma_voxels * voxel_length_;
  } else if (params_.mode == EdgeMode::Paper) {
    grid_final_sigma_ = voxel_length_;
  } else {
    // 1.5 voxels along the finest axis balances noise against partial-volume phase error,
    // but never less than one voxel along the coarsest axis, where it would alias.
    grid_final_sigma_ = std::max(1.5 * volume.min_spacing(), voxel_length_);
  }
  use_psf(params_.psf.automatic ? Vec3{} : params_.psf.sigma_mm);
  // The sampler's kernels reach at most kMaxKernelRadius voxels (a larger radius would be cut
  // to a box): the capture scales (up to D, 3 sigma) and the curvature estimate (twice the
  // final sigma, 4 sigma) along the finest axis must fit, or the result would be wrong.
  const double finest = volume.min_spacing();
  const double capture_radius = kCoarseTruncation * params_.max_distance_mm / finest;
  const double curvature_radius = 4 * 2 * final_sigma_ / finest;
  if (capture_radius > kMaxKernelRadius || curvature_radius > kMaxKernelRadius) {
    std::ostringstream m;
    m << "the Gaussian kernels would reach "
      << static_cast<int>(std::ceil(std::max(capture_radius, curvature_radius)))
      << " voxels along the finest axis (" << finest << " mm), more than the " << kMaxKernelRadius
      << " the sampler evaluates exactly:";
    if (capture_radius > kMaxKernelRadius)
      m << " give a smaller --max-distance (at most "
        << kMaxKernelRadius * finest / kCoarseTruncation << " mm)"
        << (curvature_radius > kMaxKernelRadius ? ";" : "");
    if (curvature_radius > kMaxKernelRadius)
      m << " the final scale (" << final_sigma_
        << " mm, one voxel length along the coarsest axis) is too wide for the finest axis: "
           "resample the volume to spacings within 1:"
        << static_cast<int>(kMaxKernelRadius / 8) << " of each other";
    throw InvalidParameter(m.str());
  }
  const auto [lo, hi] = volume.value_range();
  // A gradient a million times weaker than a full-range step over one voxel is "no edge".
  flat_threshold_ = 1e-6 * (static_cast<double>(hi) - lo) / voxel_length_;
}

std::vector<double> ScaleSpaceEdgeDetector::scales_mm(double capture_mm) const {
  // sigma_i = 2^(i/n) voxel lengths from sigma_max = capture down to the final sigma.
  const int n = params_.scales_per_octave;
  std::vector<double> out;
  const double top = n * std::log2(std::max(capture_mm, final_sigma_) / voxel_length_);
  for (int i = static_cast<int>(std::floor(top + 1e-9)); i >= 0; --i) {
    const double s = voxel_length_ * std::pow(2.0, static_cast<double>(i) / n);
    if (s < final_sigma_ * (1 - 1e-9)) break;
    out.push_back(s);
  }
  // A final sigma off the ladder (accurate mode's 1.5 voxel lengths) replaces a ladder scale
  // less than half a step above it: on a 1 mm grid that step was 1.587 -> 1.5 mm, a whole
  // search for a twentieth of a sigma (512^3 bench: ED 4.05 -> 3.71 s, positions within
  // 1.5e-4 mm, the phantom figures the same to 1e-4).
  // A ladder of one scale keeps it: its window is the capture's first.
  const bool close_above = out.size() > 1 && out.back() > final_sigma_ * (1 + 1e-9) &&
                           out.back() < final_sigma_ * std::pow(2.0, 0.5 / n);
  if (close_above)
    out.back() = final_sigma_;
  else if (out.empty() || out.back() > final_sigma_ * (1 + 1e-9))
    out.push_back(final_sigma_);
  return out;
}

double ScaleSpaceEdgeDetector::window_truncation(double sigma) const {
  return sigma > final_sigma_ * (1 + 1e-9) ? kCoarseTruncation : 0.0;
}

std::vector<Vec3> ScaleSpaceEdgeDetector::bright_sides(const Mesh& mesh) const {
  const std::size_t n = mesh.n_vertices();
  std::vector<Vec3> normal = vertex_normals(mesh);
  double volume6 = 0;  // six times the signed volume: negative when the normals face inward
  for (const FaceHandle f : mesh.faces()) {
    const Triangle t = mesh.triangle(f);
    volume6 += dot(mesh.position(t[0]), cross(mesh.position(t[1]), mesh.position(t[2])));
  }
  if (volume6 < 0)
    for (Vec3& x : normal) x = x * -1.0;
  if (params_.polarity != Polarity::Auto) {
    const double sign = params_.polarity == Polarity::DarkInside ? 1.0 : -1.0;
    for (Vec3& x : normal) x = x * sign;
    return normal;
  }
  // Auto: one vote per connected component (a bright bone and a dark airway in one mesh), on
  // at most kVotesPerComponent evenly strided vertices, weighted by gradient strength.
  constexpr std::size_t kVotesPerComponent = 500;
  int components = 0;
  const std::vector<int> component = vertex_components(mesh, &components);
  std::vector<std::vector<int>> members(components);
  for (std::size_t v = 0; v < n; ++v) members[component[v]].push_back(static_cast<int>(v));
  std::vector<int> voters;
  for (const auto& m : members) {
    const std::size_t k = std::min(m.size(), kVotesPerComponent);
    for (std::size_t i = 0; i < k; ++i) voters.push_back(m[i * m.size() / k]);
  }
  const double sigma = scales_mm(params_.max_distance_mm).front();
  std::vector<double> vote(voters.size(), 0.0);
  parallel_for(voters.size(), params_.threads, [&](std::size_t i) {
    const int v = voters[i];
    vote[i] =
        dot(sampler_.sample(mesh.position(v), sigma, 1, kCoarseTruncation).gradient, normal[v]);
  });
  std::vector<double> sum(components, 0.0);
  for (std::size_t i = 0; i < voters.size(); ++i)
    sum[component[voters[i]]] += vote[i];  // fixed order
  for (std::size_t v = 0; v < n; ++v)
    if (!(sum[component[v]] > 0)) normal[v] = normal[v] * -1.0;
  return normal;
}

void EdgeStatusCounts::add(EdgeStatus s) {
  switch (s) {
    case EdgeStatus::Found:
      ++found;
      break;
    case EdgeStatus::Crowded:
      ++crowded;
      break;
    case EdgeStatus::Flat:
      ++flat;
      break;
    case EdgeStatus::Outside:
      ++outside;
      break;
    case EdgeStatus::Unbracketed:
      ++unbracketed;
      break;
    case EdgeStatus::CaptureLimit:
      ++capture_limit;
      break;
    case EdgeStatus::ThinWall:
      ++thin_wall;
      break;
    case EdgeStatus::NotDetected:
      break;
  }
}

EdgeDetectorStats ScaleSpaceEdgeDetector::apply(Mesh& mesh) const {
  if (params_.psf.automatic && params_.mode == EdgeMode::Accurate && !blur_estimate_)
    throw std::logic_error("ScaleSpaceEdgeDetector: --psf auto needs estimate_blur() first");
  const std::size_t n = mesh.n_vertices();
  std::vector<EdgeLocation> found(n);
  const std::vector<Vec3> bright =
      params_.mode == EdgeMode::Accurate ? bright_sides(mesh) : std::vector<Vec3>(n);
  std::vector<std::shared_ptr<const WallProfile>> walls(n);
  std::vector<double> start_sigma(n);
  EdgeDetectorStats stats;
  const double capture = params_.max_distance_mm;
  const double coarsest = scales_mm(capture).front();
  parallel_for(n, params_.threads, [&](std::size_t v) {
    const double s = capture_start_mm(mesh, static_cast<int>(v));
    // Only a shorter ladder saves work (2d may still round down to D's top scale).
    start_sigma[v] = scales_mm(s).front() < coarsest ? s : capture;
  });
  std::vector<char> retried(n, 0), probed(n, 0);
  const bool probes = probes_walls();
  parallel_for(n, params_.threads, [&](std::size_t v) {
    const VertexHandle h(static_cast<int>(v));
    if (mesh.on_scan_cap(h)) {  // the scan ends there
      found[v] = EdgeLocation{};
      found[v].position = mesh.position(v);
      found[v].status = EdgeStatus::Outside;
      return;
    }
    // A start at the motion's scale that is the final one is tracked (locate()). Its probe is
    // not made again if it starts near where the last one saw no wall and is tracked: it then
    // ends on its own search line within a window step (and the curvature shift) of the start,
    // and the probe, which scans along that line from the edge, sees the same profile shifted
    // by the start's offset. A crowded edge (another edge pushing it: a wall's case) is
    // probed again.
    const bool near_edge = start_sigma[v] < capture && start_sigma[v] <= final_sigma_;
    const bool may_reuse =
        near_edge && probes &&
        norm(mesh.position(v) - mesh.wall_clear_at(h)) <= kWallClearReuseVoxels * voxel_length_;
    found[v] = locate(mesh.position(v), capture, bright[v], may_reuse ? nullptr : &walls[v],
                      start_sigma[v], near_edge);
    probed[v] = probes && !may_reuse;
    // A start at the motion's scale that found no maximum in its window (along this search
    // line the edge lay beyond it) searches again from D, as the first ED did.
    const EdgeStatus s = found[v].status;
    if (start_sigma[v] < capture &&
        (s == EdgeStatus::Unbracketed || s == EdgeStatus::CaptureLimit)) {
      walls[v].reset();  // a search that ends early (Flat) makes no probe of its own
      found[v] = locate(mesh.position(v), capture, bright[v], &walls[v]);
      retried[v] = 1;
      probed[v] = probes;
    } else if (may_reuse && (!found[v].tracked || s == EdgeStatus::Crowded) &&
               s != EdgeStatus::Outside && s != EdgeStatus::Flat) {
      walls[v] = probe_wall(found[v].position);  // the window took it farther, or crowded
      probed[v] = 1;
    }
  });
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t v = 0; v < n; ++v) {
    const VertexHandle h(static_cast<int>(v));
    stats.motion_scale_starts += start_sigma[v] < capture && !retried[v];
    stats.tracked += found[v].tracked;
    const EdgeStatus s = found[v].status;
    const bool ended_early = s == EdgeStatus::Outside || s == EdgeStatus::Flat;
    stats.wall_probes_reused += probes && !probed[v] && !ended_early;  // scan caps: Outside
    // Where the last probe saw no wall: a probe that saw one, a search that ended Outside or
    // Flat, and a detector without probes forget the old place.
    if (ended_early || !probes)
      mesh.wall_clear_at(h) = Vec3{nan, nan, nan};
    else if (probed[v])
      mesh.wall_clear_at(h) = walls[v] ? Vec3{nan, nan, nan} : found[v].position;
  }
  if (params_.mode == EdgeMode::Accurate && params_.correct_bias)
    stats.bias_borrowed = borrow_bias_fields(mesh, found);
  if (params_.mode == EdgeMode::Accurate && params_.correct_curvature && params_.model_shape)
    stats.shape_modelled = model_curvature_shifts(mesh, bright, found, stats.shape_reused);
  else
    for (const VertexHandle h : mesh.vertices()) mesh.shape_remainder(h) = ShapeRemainder{};
  // Thin walls: a vertex whose wall fit passed its guards goes onto its own fitted edge.
  const WallPlacements placed = place_on_walls(walls, params_.threads, wall_density_);
  if (!wall_density_) wall_density_ = placed.density;
  stats.wall_candidates = placed.candidates;
  if (placed.density) stats.wall_density = placed.density->density;
  stats.noise_sd = walls_.noise_sd();
  std::vector<double> wall_thickness(n, std::numeric_limits<double>::quiet_NaN());
  parallel_for(n, params_.threads, [&](std::size_t v) {
    const auto& w = placed.at[v];
    if (!w) return;
    EdgeLocation at;
    at.position = w->position;
    at.status = EdgeStatus::ThinWall;
    const Vec3& from = mesh.position(v);
    const double moved = norm(at.position - from);
    if (moved > params_.max_distance_mm) {  // the region of capture bounds every move
      at.position = from + (at.position - from) * (params_.max_distance_mm / moved);
      at.status = EdgeStatus::CaptureLimit;
    }
    const ScaleSpaceJet j = sampler_.sample(at.position, final_sigma_, 1);
    if (!j.inside) return;
    at.normal = normalized(j.gradient);
    at.strength = norm(j.gradient);
    found[v] = at;
    wall_thickness[v] = w->thickness_mm;
  });
  stats.vertices = static_cast<int>(n);
  std::vector<Vec3> target(n);
  for (std::size_t v = 0; v < n; ++v) target[v] = found[v].position;
  std::vector<char> held;
  const std::vector<Vec3> start = mesh.positions();
  if (params_.prevent_crossings) {
    hold_back_crossing_moves(mesh, target, params_.threads, &held);
    retry_held_back(stats, mesh, start, bright, wall_thickness, found, target, held);
    for (char h : held) stats.held_back += h;
  }
  double sum = 0;
  for (std::size_t v = 0; v < n; ++v) {
    stats.status.add(found[v].status);
    const double d = norm(target[v] - start[v]);
    sum += d;
    stats.max_move_mm = std::max(stats.max_move_mm, d);
    mesh.set_position(v, target[v]);
    const VertexHandle h(static_cast<int>(v));
    mesh.edge_status(h) = found[v].status;
    mesh.set_held_back(h, !held.empty() && held[v]);
    mesh.wall_thickness_mm(h) = wall_thickness[v];
    mesh.travel_mm(h) = 0;
    const bool placed_on_edge = on_an_edge(found[v].status) && !mesh.held_back(h);
    mesh.ed_position(h) = placed_on_edge ? target[v] : Vec3{nan, nan, nan};
  }
  stats.mean_move_mm = n ? sum / static_cast<double>(n) : 0;
  return stats;
}

double ScaleSpaceEdgeDetector::capture_start_mm(const Mesh& mesh, int v) const {
  const double d = params_.max_distance_mm;
  if (params_.mode == EdgeMode::Paper || !params_.redetect_at_motion_scale) return d;
  const VertexHandle h(v);
  const double displacement = norm(mesh.position(v) - mesh.ed_position(h));
  // NaN (never placed, or made or moved by a remesh) fails the test: D.
  if (!(displacement >= 0) || !on_an_edge(mesh.edge_status(h)) || mesh.held_back(h)) return d;
  return std::min(std::max(kMotionScaleMargin * displacement, final_sigma_), d);
}

std::vector<double> ScaleSpaceEdgeDetector::edge_strengths(const Mesh& mesh) const {
  std::vector<double> g(mesh.n_vertices(), 0.0);
  parallel_for(g.size(), params_.threads, [&](std::size_t v) {
    g[v] = norm(sampler_.sample(mesh.position(v), final_sigma_, 1).gradient);
  });
  return g;
}

double ScaleSpaceEdgeDetector::mean_inaccuracy_mm(const Mesh& mesh, std::size_t max_triangles,
                                                  InaccuracyCache* cache) const {
  const std::size_t total = mesh.n_faces();
  const std::size_t n = max_triangles && total > max_triangles ? max_triangles : total;
  auto corners_of = [&](std::size_t i) {
    const Triangle t = mesh.triangle(i * total / n);
    InaccuracyCache::Corners c;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) c[3 * k + a] = mesh.position(t[k])[a];
    return c;
  };
  std::vector<double> d(n, 0.0);
  std::vector<char> known(n, 0);
  std::vector<InaccuracyCache::Corners> corners;
  if (cache) {
    cache->begin();
    corners.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      corners[i] = corners_of(i);
      if (const double* x = cache->find(corners[i])) d[i] = *x, known[i] = 1;
    }
  }
  parallel_for(n, params_.threads, [&](std::size_t i) {
    if (known[i]) return;
    const Triangle t = mesh.triangle(i * total / n);
    const Vec3 c = (mesh.position(t[0]) + mesh.position(t[1]) + mesh.position(t[2])) / 3.0;
    // Searched within one final sigma, from that scale: a centroid next to its edge is tracked
    // (locate()), without the window.
    const EdgeLocation e = locate(c, final_sigma_, {}, nullptr, final_sigma_, true);
    d[i] = norm(e.position - c);
  });
  if (cache)
    for (std::size_t i = 0; i < n; ++i) cache->store(corners[i], d[i]);
  double sum = 0;
  for (double x : d) sum += x;  // fixed order: independent of the thread count
  return n ? sum / static_cast<double>(n) : 0;
}

}  // namespace refine
