// ED's curvature shift beyond first order. The first-order shift (edge_dislocation.cpp)
// reads the isophote's curvature from the image, which is exact for a blurred ball only: where
// the principal curvatures differ, or change within the blur (an ellipsoid's tips and flat
// poles), or where the ball is small against the blur, the shift came out short or long by up
// to a tenth of a voxel. Here the placed mesh itself is blurred (blurred_mesh_model.h): on it
// the exact shift (from its own gradient maximum back to its surface) and the first-order one
// (from its own isophote, read as the image's was) can both be computed, and their difference,
// the remainder, is added to each vertex the detector found beyond a ball's shape.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <unordered_map>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh.h"
#include "refine/ops/blurred_mesh_model.h"
#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// A jet sums the model's integration points within this many blur sigmas (along the widest
// axis) of where it is taken: the slope along the line and the curvature reading weigh far
// points by their distance squared (on a clean sphere 3.5 sigmas left 0.0029 voxel of noise in
// the reading, 4.5 0.0014; the line search's 3.5 sigmas moved a ball of radius 3 with PSF 1 by
// +0.007 voxel). The model's faces are taken within the reading's reach, which covers the line
// search's since the reading's scale is never finer. The grid's cells are kCellSigmas wide.
constexpr double kCellSigmas = 3.5;
constexpr double kLineSupportSigmas = 4.5;
constexpr double kReadingSupportSigmas = 4.5;
static_assert(kLineSupportSigmas <= kReadingSupportSigmas);
// Patches are split where an edge is longer than this many final sigmas (finer changed the
// shift on a sphere by under 1e-5 voxel).
constexpr double kPatchEdgeSigmas = 1.5;
// Only vertices whose edges are at most this many sigmas of their maximum's scale long are
// modelled: a coarser mesh does not tell the surface at the blur's scale (between its
// vertices the patches are guesses), and would cost many patch points.
constexpr double kMaxEdgeSigmas = 2.0;
// The remainder's noise is the vertex's own offset (the blurred mesh's maximum follows the
// neighbours, the vertex does not): it is averaged over this many rings of neighbours, the
// shape's part staying (on a sphere with noise 5 the mean error 0.035 -> 0.025 voxel).
constexpr int kRemainderRings = 2;
// A vertex placed within this many sigmas of where the last ED modelled it keeps that
// remainder: the shape there is the same (the protocol's later EDs mostly track their edges).
constexpr double kReuseSigmas = 0.25;
constexpr double kMaxRemainderVoxels = 0.1;

// A bound on the largest eigenvalue: the largest absolute row sum.
double spectral_bound(const Mat3& m) {
  double out = 0;
  for (const auto& row : m)
    out = std::max(out, std::abs(row[0]) + std::abs(row[1]) + std::abs(row[2]));
  return out;
}

Mat3 plus_isotropic(Mat3 m, double variance) {
  for (int a = 0; a < 3; ++a) m[a][a] += variance;
  return m;
}

// The vertices within `rings` edges of v (itself included), sorted.
std::vector<int> neighbourhood(const Mesh& mesh, int v, int rings) {
  std::vector<int> near = {v};
  for (int k = 0; k < rings; ++k) {
    std::vector<int> grown = near;
    for (const int u : near)
      for (const VertexHandle w : mesh.vv_range(VertexHandle(u))) grown.push_back(w.idx());
    std::sort(grown.begin(), grown.end());
    grown.erase(std::unique(grown.begin(), grown.end()), grown.end());
    near.swap(grown);
  }
  return near;
}

// Per face: whether it comes within `reach` of one of the vertices `of` (at `at`), taking in
// a quarter of its radius more for the bulge of its curved patch; then grown by the faces
// that share a corner with those, so that every corner within reach has all its faces (its
// normal, which bends the patches, comes from them).
std::vector<char> faces_within(const Mesh& mesh, const std::vector<Vec3>& at,
                               const std::vector<int>& of, double reach) {
  // Cells of `reach` in a hash keyed by their clamped integer coordinates (points beyond
  // +-2^20 cells share the outermost ones; the exact distance decides).
  // Cells as wide as the reach plus the largest face radius tested by cells (larger faces are
  // tested against every vertex): a face's vertices within reach then lie in the 27 cells
  // about its centroid's.
  constexpr double kMaxCellRadii = 4;
  auto face_radius = [&](const Triangle& t, Vec3& centroid) {
    centroid = (at[t[0]] + at[t[1]] + at[t[2]]) / 3.0;
    return 1.25 * std::sqrt(std::max({sqrnorm(at[t[0]] - centroid), sqrnorm(at[t[1]] - centroid),
                                      sqrnorm(at[t[2]] - centroid)}));
  };
  double largest = 0;
  for (const FaceHandle f : mesh.faces()) {
    Vec3 c;
    const double r = face_radius(mesh.triangle(f), c);
    if (std::isfinite(r) && r <= kMaxCellRadii * reach) largest = std::max(largest, r);
  }
  const double width = reach + largest;
  auto cell = [&](double x) {
    return static_cast<std::int64_t>(std::clamp(std::floor(x / width), -1048575.0, 1048575.0));
  };
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x + 1048576) << 42) |
           (static_cast<std::uint64_t>(y + 1048576) << 21) |
           static_cast<std::uint64_t>(z + 1048576);
  };
  std::unordered_map<std::uint64_t, std::vector<int>> cells;
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (const int v : of) {
    cells[key(cell(at[v].x), cell(at[v].y), cell(at[v].z))].push_back(v);
    lo = {std::min(lo.x, at[v].x), std::min(lo.y, at[v].y), std::min(lo.z, at[v].z)};
    hi = {std::max(hi.x, at[v].x), std::max(hi.y, at[v].y), std::max(hi.z, at[v].z)};
  }
  std::vector<char> within(mesh.n_faces(), 0);
  for (const FaceHandle f : mesh.faces()) {
    const Triangle t = mesh.triangle(f);
    const Vec3 c = (at[t[0]] + at[t[1]] + at[t[2]]) / 3.0;
    if (!is_finite(c)) continue;
    const double radius =
        1.25 *
        std::sqrt(std::max({sqrnorm(at[t[0]] - c), sqrnorm(at[t[1]] - c), sqrnorm(at[t[2]] - c)}));
    const double margin = reach + radius;
    if (c.x < lo.x - margin || c.y < lo.y - margin || c.z < lo.z - margin || c.x > hi.x + margin ||
        c.y > hi.y + margin || c.z > hi.z + margin)
      continue;
    const double r2 = margin * margin;
    char& out = within[f.idx()];
    if (radius > kMaxCellRadii * reach) {
      for (const int v : of)
        if (sqrnorm(at[v] - c) <= r2) {
          out = 1;
          break;
        }
      continue;
    }
    const std::int64_t cx = cell(c.x), cy = cell(c.y), cz = cell(c.z);
    for (int dz = -1; dz <= 1 && !out; ++dz)
      for (int dy = -1; dy <= 1 && !out; ++dy)
        for (int dx = -1; dx <= 1 && !out; ++dx) {
          const auto it = cells.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells.end()) continue;
          for (const int v : it->second)
            if (sqrnorm(at[v] - c) <= r2) {
              out = 1;
              break;
            }
        }
  }
  std::vector<char> corner(mesh.n_vertices(), 0);
  for (const FaceHandle f : mesh.faces())
    if (within[f.idx()])
      for (const int v : mesh.triangle(f)) corner[v] = 1;
  std::vector<char> grown(mesh.n_faces(), 0);
  for (const FaceHandle f : mesh.faces()) {
    const Triangle t = mesh.triangle(f);
    grown[f.idx()] = (corner[t[0]] || corner[t[1]] || corner[t[2]]) && is_finite(at[t[0]]) &&
                     is_finite(at[t[1]]) && is_finite(at[t[2]]);
  }
  return grown;
}

}  // namespace

int ScaleSpaceEdgeDetector::model_curvature_shifts(Mesh& mesh, const std::vector<Vec3>& bright,
                                                   std::vector<EdgeLocation>& found,
                                                   int& reused) const {
  reused = 0;
  const std::size_t n = mesh.n_vertices();
  std::vector<double> longest_edge(n, 0.0);
  for (const EdgeHandle eh : mesh.edges()) {
    const HalfedgeHandle h = mesh.halfedge_handle(eh, 0);
    const int a = mesh.from_vertex_handle(h).idx(), b = mesh.to_vertex_handle(h).idx();
    const double l = norm(found[a].position - found[b].position);
    longest_edge[a] = std::max(longest_edge[a], l);
    longest_edge[b] = std::max(longest_edge[b], l);
  }
  // The vertices to model, and those of them whose last remainder still holds.
  std::vector<double> remainder(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<char> modelled_here(n, 0), reuses(n, 0);
  std::vector<int> modelled, fresh;
  double reach = 0, narrowest = std::numeric_limits<double>::infinity(), widest = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const EdgeLocation& e = found[v];
    const MaximumCorrection& c = e.correction;
    const VertexHandle h(static_cast<int>(v));
    ShapeRemainder& kept = mesh.shape_remainder(h);
    if (e.status != EdgeStatus::Found || !c.beyond_ball || !(c.sigma > 0) ||
        !(c.curvature_sigma > 0) || !is_finite(c.line) || !is_finite(c.curvature_shift) ||
        !is_finite(e.normal) || !(longest_edge[v] > 0) ||
        !(longest_edge[v] <= kMaxEdgeSigmas * c.sigma)) {
      kept = ShapeRemainder{};
      continue;
    }
    modelled.push_back(static_cast<int>(v));
    modelled_here[v] = 1;
    if (std::isfinite(kept.mm) && kept.sigma == c.sigma &&
        kept.curvature_sigma == c.curvature_sigma &&
        norm(e.position - kept.at) <= kReuseSigmas * c.sigma) {
      remainder[v] = kept.mm;
      reuses[v] = 1;
      continue;
    }
    fresh.push_back(static_cast<int>(v));
    // The farthest a jet of this vertex reaches: the line search (widened up to 2.1 sigma
    // beyond the guess) and the curvature reading about the maximum found there.
    const double travel = std::abs(dot(c.curvature_shift, c.line)) + 2.1 * c.sigma;
    const double reading = std::sqrt(
        spectral_bound(plus_isotropic(intrinsic_blur_, c.curvature_sigma * c.curvature_sigma)));
    reach = std::max(reach, travel + kReadingSupportSigmas * reading);
    narrowest = std::min(narrowest, c.sigma);
    widest = std::max(widest, c.sigma);
  }
  if (modelled.empty()) return 0;
  if (!fresh.empty()) {
    std::vector<Vec3> at(n), away(n);
    for (std::size_t v = 0; v < n; ++v) {
      at[v] = found[v].position;
      away[v] = bright[v] * -1.0;
    }
    // The triangles within reach of a vertex to model (the others add nothing to its jets: on
    // the 512^3 bench, 2.5k of 205k vertices modelled, building the whole mesh's copy took
    // longer than the modelling), with whether they lie on the border or have a corner that
    // no edge placed (flat, outside, unbracketed, never detected: millimetres off the
    // surface, a dent in the model), either of which makes a support that meets them open.
    const std::vector<char> near_fresh = faces_within(mesh, at, fresh, reach);
    std::vector<Triangle> triangles;
    std::vector<char> border;
    for (const FaceHandle f : mesh.faces())
      if (near_fresh[f.idx()]) {
        triangles.push_back(mesh.triangle(f));
        bool unplaced = false;
        for (const int v : triangles.back()) {
          const EdgeStatus st = found[v].status;
          // A vertex at the capture limit went D towards an edge beyond D: from a poor mesh
          // usually a few tenths of a millimetre short (issue 12's ellipsoid: edges 4.02-4.12
          // mm away, D 4). Counted as unplaced, half that ellipsoid's first ED went unmodelled
          // (mean 0.0164 -> 0.0195 mm).
          unplaced |= !on_an_edge(st) && st != EdgeStatus::CaptureLimit;
        }
        border.push_back(mesh.is_boundary(f) || unplaced);
      }
    const double cell =
        kCellSigmas * std::sqrt(spectral_bound(plus_isotropic(intrinsic_blur_, widest * widest)));
    const BlurredMeshModel model(triangles, border, at, away, cell, kPatchEdgeSigmas * narrowest);
    parallel_for(fresh.size(), params_.threads, [&](std::size_t i) {
      const int v = fresh[i];
      remainder[v] = shape_remainder(model, at[v], found[v]);
    });
    for (const int v : fresh) {
      const MaximumCorrection& c = found[v].correction;
      ShapeRemainder& kept = mesh.shape_remainder(VertexHandle(v));
      kept = ShapeRemainder{};
      if (!std::isfinite(remainder[v])) continue;
      kept.mm = remainder[v];
      kept.sigma = c.sigma;
      kept.curvature_sigma = c.curvature_sigma;
      kept.at = found[v].position;
    }
  }
  int moved = 0;
  for (const int v : modelled) {
    if (!std::isfinite(remainder[v])) continue;
    double sum = 0;
    int count = 0;
    for (const int u : neighbourhood(mesh, v, kRemainderRings))
      if (modelled_here[u] && std::isfinite(remainder[u])) sum += remainder[u], ++count;
    // At most a tenth of a voxel length: the remainders measured on the phantoms stay under
    // 0.15 mm on a 2 mm grid (a tip of 4.8 mm under 2.4 mm of blur); more is the model's own
    // failure (a surface it does not represent), not a shape's.
    const double cap = kMaxRemainderVoxels * voxel_length_;
    const Vec3 p =
        found[v].position + normalized(found[v].normal) * std::clamp(sum / count, -cap, cap);
    // The region of capture bounds every move.
    if (norm(p - mesh.position(v)) > params_.max_distance_mm) continue;
    found[v].position = p;
    ++moved;
    reused += reuses[v];
  }
  return moved;
}

double ScaleSpaceEdgeDetector::shape_remainder(const BlurredMeshModel& model, const Vec3& at,
                                               const EdgeLocation& e) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const MaximumCorrection& c = e.correction;
  // The blur at the maximum's scale and at the curvature reading's, as in the detector.
  const Mat3 blur = plus_isotropic(intrinsic_blur_, c.sigma * c.sigma);
  const Mat3 reading_blur = plus_isotropic(intrinsic_blur_, c.curvature_sigma * c.curvature_sigma);
  const Mat3 inv = inverse(blur), reading_inv = inverse(reading_blur);
  const Vec3& d = c.line;
  // The blurred mesh's maximum along the search line through the vertex, near where the
  // first-order shift puts it: a narrow bracket, widened where it holds no root.
  const double guess = -dot(c.curvature_shift, d);
  const double narrow = 0.1 * c.sigma, step = 0.5 * c.sigma;
  constexpr int kWidenings = 4;
  // The support of the narrow bracket first, the widened one's only where it is needed: the
  // line search is most of the model's cost, and a support wide enough for every widening
  // holds 2.5 times the points (ch2better from its threshold: 64k of 129k vertices modelled).
  const double reach = kLineSupportSigmas * std::sqrt(spectral_bound(blur)) + std::abs(guess);
  // The reading below takes the support of the maximum found, which lies within `farthest`
  // of the vertex: a border point closer than the reading's reach less that opens it
  // whatever the search finds (on a brain surface, a sixth of the vertices modelled searched
  // the whole line first).
  const double reading_reach = kReadingSupportSigmas * std::sqrt(spectral_bound(reading_blur));
  const double farthest = (std::abs(guess) + narrow + kWidenings * step) * norm(d);
  if (reading_reach > farthest && model.open_within(at, reading_reach - farthest)) return nan;
  BlurredMeshModel::Support s = model.support(at, reach + narrow);
  if (s.open || s.points.empty()) return nan;
  auto slope = [&](double t) {  // d|grad L|/dt times |grad L|
    const BlurredMeshModel::Jet j = model.jet(at + d * t, inv, s);
    double out = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) out += j.gradient[b] * d[a] * j.hessian[a][b];
    return out;
  };
  double a = guess - narrow, b = guess + narrow;
  double fa = slope(a), fb = slope(b);
  if (!(fa > 0 && fb < 0)) {
    s = model.support(at, reach + narrow + kWidenings * step);
    if (s.open) return nan;
    fa = slope(a), fb = slope(b);  // on the wider support, as every later slope
  }
  for (int widen = 0; widen < kWidenings && !(fa > 0 && fb < 0); ++widen) {
    if (!(fa > 0)) a -= step, fa = slope(a);
    if (!(fb < 0)) b += step, fb = slope(b);
  }
  if (!(fa > 0 && fb < 0)) return nan;
  // Illinois regula falsi, as refine_along_line.
  const double tol = 1e-4 * voxel_length_;
  int side = 0;
  for (int it = 0; it < 60 && b - a > tol; ++it) {
    const double x = (a * fb - b * fa) / (fb - fa);
    const double fx = slope(x);
    if (fx > 0) {
      a = x, fa = fx;
      if (side == -1) fb *= 0.5;
      side = -1;
    } else {
      b = x, fb = fx;
      if (side == 1) fa *= 0.5;
      side = 1;
    }
    if (fx == 0) break;
  }
  const Vec3 q = at + d * ((a * fb - b * fa) / (fb - fa));
  // What the first-order shift makes of the model's own maximum, from its isophote read at the
  // image's scale.
  const BlurredMeshModel::Support wide = model.support(q, reading_reach);
  if (wide.open || wide.points.empty()) return nan;
  const BlurredMeshModel::Jet r = model.jet(q, reading_inv, wide);
  if (!(norm(r.gradient) > 0)) return nan;
  ScaleSpaceJet reading;
  reading.gradient = r.gradient;
  for (int x = 0; x < 3; ++x)
    for (int y = 0; y < 3; ++y) reading.hessian[x][y] = 0.5 * (r.hessian[x][y] + r.hessian[y][x]);
  reading.inside = true;
  const Vec3 first_order = first_order_curvature_shift(reading, blur);
  const double rest = dot(at - q - first_order, normalized(e.normal));
  return std::isfinite(rest) ? rest : nan;
}

}  // namespace refine
