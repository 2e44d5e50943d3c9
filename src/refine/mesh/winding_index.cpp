#include "refine/mesh/winding_index.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace refine {
namespace {

// Twice the signed area of (a, b, p) in the projection, evaluated with a and b in one fixed
// order, so that the edge's two triangles get values of exactly opposite sign.
double edge_function(double au, double av, double bu, double bv, double pu, double pv) {
  const bool ordered = au < bu || (au == bu && av < bv);
  if (ordered) return (bu - au) * (pv - av) - (bv - av) * (pu - au);
  return -((au - bu) * (pv - bv) - (av - bv) * (pu - bu));
}

// On average a triangle lies over at most this many cells; long slivers across the projection
// (a CAD tube along a diagonal) would otherwise fill the grid with entries.
constexpr double kMaxCellsPerTriangle = 8;

}  // namespace

// Along no grid plane or diagonal.
const Vec3 WindingIndex::kObliqueRay = normalized(Vec3{0.3127, 0.2195, 0.9241});

WindingIndex::WindingIndex(const TriangleSoup& mesh, const std::vector<int>& faces, const Vec3& ray)
    : ray_(normalized(ray)) {
  // A right-handed frame (u, v, ray).
  const Vec3 helper = std::abs(ray_.y) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  u_axis_ = normalized(cross(helper, ray_));
  v_axis_ = cross(ray_, u_axis_);
  triangles_.reserve(faces.size());
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (const int f : faces) {
    Projected t;
    for (int c = 0; c < 3; ++c) {
      const Vec3& p = mesh.positions[mesh.triangles[f][c]];
      t.u[c] = dot(p, u_axis_), t.v[c] = dot(p, v_axis_), t.w[c] = dot(p, ray_);
    }
    const double area =
        (t.u[1] - t.u[0]) * (t.v[2] - t.v[0]) - (t.v[1] - t.v[0]) * (t.u[2] - t.u[0]);
    if (area == 0) continue;  // edge-on: the ray grazes it
    t.sign = area > 0 ? 1 : -1;
    for (int c = 0; c < 3; ++c) {
      u_lo = std::min(u_lo, t.u[c]), u_hi = std::max(u_hi, t.u[c]);
      v_lo = std::min(v_lo, t.v[c]), v_hi = std::max(v_hi, t.v[c]);
    }
    triangles_.push_back(t);
  }
  if (triangles_.empty()) return;
  u0_ = u_lo, v0_ = v_lo;
  // About one triangle per cell, fewer cells where the triangles' boxes would cover too many.
  int cells =
      std::clamp(static_cast<int>(std::sqrt(static_cast<double>(triangles_.size()))), 1, 4096);
  std::vector<std::array<int, 4>> range(triangles_.size());  // i0, j0, i1, j1
  for (;; cells = std::max(1, cells / 2)) {
    cell_ = std::max(u_hi - u_lo, v_hi - v_lo) / cells * (1 + 1e-12) + 1e-300;
    nu_ = std::clamp(static_cast<int>((u_hi - u_lo) / cell_) + 1, 1, cells);
    nv_ = std::clamp(static_cast<int>((v_hi - v_lo) / cell_) + 1, 1, cells);
    double entries = 0;
    for (std::size_t k = 0; k < triangles_.size(); ++k) {
      const Projected& t = triangles_[k];
      std::array<int, 4>& r = range[k];
      cell_of(std::min({t.u[0], t.u[1], t.u[2]}), std::min({t.v[0], t.v[1], t.v[2]}), r[0], r[1]);
      cell_of(std::max({t.u[0], t.u[1], t.u[2]}), std::max({t.v[0], t.v[1], t.v[2]}), r[2], r[3]);
      entries += (r[2] - r[0] + 1.0) * (r[3] - r[1] + 1.0);
    }
    if (entries <= kMaxCellsPerTriangle * static_cast<double>(triangles_.size()) || cells == 1)
      break;
  }
  cell_start_.assign(static_cast<std::size_t>(nu_) * nv_ + 1, 0);
  for (const std::array<int, 4>& r : range)
    for (int i = r[0]; i <= r[2]; ++i)
      for (int j = r[1]; j <= r[3]; ++j) ++cell_start_[static_cast<std::size_t>(i) * nv_ + j + 1];
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_triangles_.resize(cell_start_.back());
  std::vector<std::size_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t k = 0; k < triangles_.size(); ++k) {
    const std::array<int, 4>& r = range[k];
    for (int i = r[0]; i <= r[2]; ++i)
      for (int j = r[1]; j <= r[3]; ++j)
        cell_triangles_[fill[static_cast<std::size_t>(i) * nv_ + j]++] = static_cast<int>(k);
  }
}

void WindingIndex::cell_of(double u, double v, int& i, int& j) const {
  // Clamped before the cast: a point far from a small surface is beyond int's range.
  i = static_cast<int>(std::clamp(std::floor((u - u0_) / cell_), 0.0, nu_ - 1.0));
  j = static_cast<int>(std::clamp(std::floor((v - v0_) / cell_), 0.0, nv_ - 1.0));
}

int WindingIndex::winding_number(const Vec3& p) const {
  if (triangles_.empty()) return 0;
  const double pu = dot(p, u_axis_), pv = dot(p, v_axis_), pw = dot(p, ray_);
  int i, j;
  cell_of(pu, pv, i, j);
  const std::size_t c = static_cast<std::size_t>(i) * nv_ + j;
  int winding = 0;
  for (std::size_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const Projected& t = triangles_[cell_triangles_[k]];
    // Inside when every edge function has the triangle's own sign; on an edge (0) the point is
    // inside for the one of the edge's two triangles that runs it from its lower end (by u,
    // then v) where the triangles face along the ray, from its upper end where they face back.
    double e[3], s = 0;
    bool inside = true;
    for (int a = 0; a < 3 && inside; ++a) {
      const int b = (a + 1) % 3;
      e[a] = edge_function(t.u[a], t.v[a], t.u[b], t.v[b], pu, pv) * t.sign;
      const bool from_lower = t.u[a] < t.u[b] || (t.u[a] == t.u[b] && t.v[a] < t.v[b]);
      inside = e[a] > 0 || (e[a] == 0 && from_lower == (t.sign > 0));
      s += e[a];
    }
    if (!inside || !(s > 0)) continue;
    // The ray's height where it meets the triangle: each edge function weighs the corner
    // opposite its edge.
    const double w = (e[1] * t.w[0] + e[2] * t.w[1] + e[0] * t.w[2]) / s;
    if (w > pw) winding += t.sign;
  }
  return winding;
}

}  // namespace refine
