#include "refine/mesh/winding_index.h"

#include <algorithm>
#include <cmath>

namespace refine {
namespace {

// A right-handed frame (u, v, ray) along no grid plane or diagonal.
const Vec3 kRay = normalized(Vec3{0.3127, 0.2195, 0.9241});
const Vec3 kU = normalized(cross(Vec3{0, 1, 0}, kRay));
const Vec3 kV = cross(kRay, kU);

// Twice the signed area of (a, b, p) in the projection.
double edge_function(double au, double av, double bu, double bv, double pu, double pv) {
  return (bu - au) * (pv - av) - (bv - av) * (pu - au);
}

}  // namespace

WindingIndex::WindingIndex(const TriangleSoup& mesh, const std::vector<int>& faces) {
  triangles_.reserve(faces.size());
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (int f : faces) {
    Projected t;
    for (int c = 0; c < 3; ++c) {
      const Vec3& p = mesh.positions[mesh.triangles[f][c]];
      t.u[c] = dot(p, kU), t.v[c] = dot(p, kV), t.w[c] = dot(p, kRay);
      u_lo = std::min(u_lo, t.u[c]), u_hi = std::max(u_hi, t.u[c]);
      v_lo = std::min(v_lo, t.v[c]), v_hi = std::max(v_hi, t.v[c]);
    }
    const double area = edge_function(t.u[0], t.v[0], t.u[1], t.v[1], t.u[2], t.v[2]);
    if (area == 0) continue;  // edge-on: the ray grazes it
    t.sign = area > 0 ? 1 : -1;
    triangles_.push_back(t);
  }
  if (triangles_.empty()) return;
  // About one triangle per cell.
  const double extent = std::max(u_hi - u_lo, v_hi - v_lo);
  const double cells = std::max(1.0, std::sqrt(static_cast<double>(triangles_.size())));
  cell_ = std::max(extent / cells, 1e-9);
  u0_ = u_lo, v0_ = v_lo;
  nu_ = std::clamp(static_cast<int>((u_hi - u_lo) / cell_) + 1, 1, 4096);
  nv_ = std::clamp(static_cast<int>((v_hi - v_lo) / cell_) + 1, 1, 4096);
  cell_ = std::max((u_hi - u_lo) / nu_, (v_hi - v_lo) / nv_) * (1 + 1e-12) + 1e-12;
  std::vector<int> count(static_cast<std::size_t>(nu_) * nv_ + 1, 0);
  auto each_cell = [&](const Projected& t, auto&& visit) {
    int i0, j0, i1, j1;
    cell_of(std::min({t.u[0], t.u[1], t.u[2]}), std::min({t.v[0], t.v[1], t.v[2]}), i0, j0);
    cell_of(std::max({t.u[0], t.u[1], t.u[2]}), std::max({t.v[0], t.v[1], t.v[2]}), i1, j1);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j) visit(i * nv_ + j);
  };
  for (const Projected& t : triangles_) each_cell(t, [&](int c) { ++count[c + 1]; });
  for (std::size_t c = 1; c < count.size(); ++c) count[c] += count[c - 1];
  cell_start_ = count;
  cell_triangles_.resize(count.back());
  for (std::size_t k = 0; k < triangles_.size(); ++k)
    each_cell(triangles_[k], [&](int c) { cell_triangles_[count[c]++] = static_cast<int>(k); });
}

int WindingIndex::cell_of(double u, double v, int& i, int& j) const {
  i = std::clamp(static_cast<int>(std::floor((u - u0_) / cell_)), 0, nu_ - 1);
  j = std::clamp(static_cast<int>(std::floor((v - v0_) / cell_)), 0, nv_ - 1);
  return i * nv_ + j;
}

int WindingIndex::winding_number(const Vec3& p) const {
  if (triangles_.empty()) return 0;
  const double pu = dot(p, kU), pv = dot(p, kV), pw = dot(p, kRay);
  int i, j;
  const int c = cell_of(pu, pv, i, j);
  int winding = 0;
  for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const Projected& t = triangles_[cell_triangles_[k]];
    // Inside when every edge function has the triangle's own sign; a point on an edge counts
    // for the triangle on one side only (0 is taken as inside for one orientation of the
    // edge's end points, outside for the other).
    double e[3], s = 0;
    bool inside = true;
    for (int a = 0; a < 3 && inside; ++a) {
      const int b = (a + 1) % 3;
      e[a] = edge_function(t.u[a], t.v[a], t.u[b], t.v[b], pu, pv) * t.sign;
      const bool tie_inside =
          t.u[a] < t.u[b] || (t.u[a] == t.u[b] && t.v[a] < t.v[b]) ? t.sign > 0 : t.sign < 0;
      inside = e[a] > 0 || (e[a] == 0 && tie_inside);
      s += e[a];
    }
    if (!inside || !(s > 0)) continue;
    // The ray's height over the point where it meets the triangle (barycentric in the
    // projection: the edge function opposite each corner).
    const double w = (e[1] * t.w[0] + e[2] * t.w[1] + e[0] * t.w[2]) / s;
    if (w > pw) winding += t.sign;
  }
  return winding;
}

}  // namespace refine
