#include "refine/ops/blurred_mesh_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>

namespace refine {
namespace {

// Degree-two Gauss points of a triangle (barycentric), weight 1/3 each.
constexpr int kMaxSplit = 3;
constexpr double kQuadrature[3][3] = {
    {2.0 / 3, 1.0 / 6, 1.0 / 6}, {1.0 / 6, 2.0 / 3, 1.0 / 6}, {1.0 / 6, 1.0 / 6, 2.0 / 3}};

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

// Per triangle: whether one of its edges has no second triangle.
std::vector<char> border_triangles(const std::vector<Triangle>& triangles) {
  std::vector<std::uint64_t> keys;
  keys.reserve(3 * triangles.size());
  for (const Triangle& t : triangles)
    for (int k = 0; k < 3; ++k) keys.push_back(edge_key(t[k], t[(k + 1) % 3]));
  std::vector<std::uint64_t> sorted = keys;
  std::sort(sorted.begin(), sorted.end());
  std::vector<char> out(triangles.size(), 0);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto range = std::equal_range(sorted.begin(), sorted.end(), keys[3 * f + k]);
      if (range.second - range.first < 2) out[f] = 1;
    }
  return out;
}

// +1 or -1 per triangle: the orientation of its component that points along `away` for most
// of its area. A folded triangle keeps the mesh's winding, so that the fold's two layers
// cancel, as the divergence theorem needs.
std::vector<double> component_sides(const std::vector<Triangle>& triangles,
                                    const std::vector<Vec3>& positions,
                                    const std::vector<Vec3>& away) {
  std::vector<int> root(positions.size());
  for (std::size_t v = 0; v < root.size(); ++v) root[v] = static_cast<int>(v);
  auto find = [&](int v) {
    while (root[v] != v) v = root[v] = root[root[v]];
    return v;
  };
  for (const Triangle& t : triangles)
    for (int k = 1; k < 3; ++k) root[find(t[k])] = find(t[0]);
  std::vector<double> vote(positions.size(), 0.0);
  for (const Triangle& t : triangles) {
    const Vec3 c = cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    vote[find(t[0])] += dot(c, away[t[0]] + away[t[1]] + away[t[2]]);
  }
  std::vector<double> side(triangles.size());
  for (std::size_t f = 0; f < triangles.size(); ++f)
    side[f] = vote[find(triangles[f][0])] >= 0 ? 1.0 : -1.0;
  return side;
}

}  // namespace

BlurredMeshModel::BlurredMeshModel(const std::vector<Triangle>& triangles,
                                   const std::vector<char>& border_of,
                                   const std::vector<Vec3>& positions,
                                   const std::vector<Vec3>& away, double cell_mm,
                                   double max_edge_mm) {
  const std::vector<char> border =
      border_of.size() == triangles.size() ? border_of : border_triangles(triangles);
  const std::vector<double> side = component_sides(triangles, positions, away);
  // Unit vertex normals out of V by Max's weights: exact where a vertex and its neighbours lie
  // on a sphere, however irregular the triangles (area weights are not).
  std::vector<Vec3> normal(positions.size());
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    const Triangle& t = triangles[f];
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = positions[t[(k + 1) % 3]] - positions[t[k]];
      const Vec3 b = positions[t[(k + 2) % 3]] - positions[t[k]];
      const double w = sqrnorm(a) * sqrnorm(b);
      if (w > 0) normal[t[k]] += cross(a, b) * (side[f] / w);
    }
  }
  for (Vec3& n : normal) n = normalized(n);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    Triangle t = triangles[f];
    if (side[f] < 0) std::swap(t[1], t[2]);
    const Vec3 p0 = positions[t[0]], p1 = positions[t[1]], p2 = positions[t[2]];
    const Vec3 e1 = p1 - p0, e2 = p2 - p0;
    const Vec3 c = cross(e1, e2);
    if (!(norm(c) > 0)) continue;
    const Vec3 n = normalized(c);
    const Vec3 n0 = normal[t[0]], n1 = normal[t[1]], n2 = normal[t[2]];
    // Normal curvature times length squared along each edge, from the vertex normals:
    // (n_j - n_i) . (p_j - p_i) is e^2 / R on a circle of radius R.
    const double b01 = dot(n1 - n0, e1), b12 = dot(n2 - n1, p2 - p1), b20 = dot(n0 - n2, p0 - p2);
    // The patch p0 + u e1 + v e2 + s(u, v) d(u, v): s = 1/2 sum l_i l_j b_ij lies on the
    // sphere through the corners to second order, and d is the interpolated vertex normal, so
    // that two triangles bend their common edge alike (each along its own normal, they would
    // leave gaps between them: 0.4 % of a sphere's area). Its area element is p_u x p_v.
    auto add = [&](double u, double v, double weight) {
      const double l0 = 1 - u - v, l1 = u, l2 = v;
      const double s = 0.5 * (l0 * l1 * b01 + l1 * l2 * b12 + l2 * l0 * b20);
      const double su = 0.5 * ((l0 - l1) * b01 + l2 * b12 - l2 * b20);
      const double sv = 0.5 * (-l1 * b01 + l1 * b12 + (l0 - l2) * b20);
      Vec3 d = n, du, dv;
      const Vec3 sum = n0 * l0 + n1 * l1 + n2 * l2;
      const double len = norm(sum);
      if (len > 0.5) {  // vertex normals within 120 degrees of each other
        d = sum / len;
        const Vec3 nu = n1 - n0, nv = n2 - n0;
        du = (nu - d * dot(d, nu)) / len;
        dv = (nv - d * dot(d, nv)) / len;
      }
      const Vec3 pu = e1 + d * su + du * s, pv = e2 + d * sv + dv * s;
      const Point point{p0 + e1 * u + e2 * v + d * s, cross(pu, pv) * weight};
      if (!is_finite(point.at) || !is_finite(point.flux)) return;
      points_.push_back(point);
      on_border_.push_back(border[f]);
    };
    const double longest = std::max({norm(e1), norm(e2), norm(p2 - p1)});
    // At most 3 x 3: a patch that long is a guess between its corners anyway.
    const int m = static_cast<int>(
        std::clamp(std::ceil(longest / max_edge_mm), 1.0, static_cast<double>(kMaxSplit)));
    const double weight = 0.5 / (3.0 * m * m);  // parameter area 1/(2 m^2), three points
    for (int i = 0; i < m; ++i)
      for (int j = 0; i + j < m; ++j)
        // The sub-triangle (i, j), (i + 1, j), (i, j + 1) and, where there is one, the one
        // opposite it, (i + 1, j), (i + 1, j + 1), (i, j + 1).
        for (int flip = 0; flip < (i + j + 1 < m ? 2 : 1); ++flip) {
          const std::array<double, 3> cu = flip ? std::array<double, 3>{i + 1.0, i + 1.0, i + 0.0}
                                                : std::array<double, 3>{i + 0.0, i + 1.0, i + 0.0};
          const std::array<double, 3> cv = flip ? std::array<double, 3>{j + 0.0, j + 1.0, j + 1.0}
                                                : std::array<double, 3>{j + 0.0, j + 0.0, j + 1.0};
          for (const auto& l : kQuadrature)
            add((l[0] * cu[0] + l[1] * cu[1] + l[2] * cu[2]) / m,
                (l[0] * cv[0] + l[1] * cv[1] + l[2] * cv[2]) / m, weight);
        }
  }
  cell_ = std::max(cell_mm, 1e-6);
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (const Point& q : points_) {
    lo = {std::min(lo.x, q.at.x), std::min(lo.y, q.at.y), std::min(lo.z, q.at.z)};
    hi = {std::max(hi.x, q.at.x), std::max(hi.y, q.at.y), std::max(hi.z, q.at.z)};
  }
  if (points_.empty()) lo = hi = {};
  lo_ = lo;
  // At most about four cells a point: a far-flung corner must not make the grid huge.
  const double budget = 4.0 * static_cast<double>(points_.size()) + 64;
  auto cells = [&](double extent) { return std::floor(extent / cell_) + 1; };
  while (cells(hi.x - lo.x) * cells(hi.y - lo.y) * cells(hi.z - lo.z) > budget &&
         std::isfinite(cell_))
    cell_ *= 2;
  nx_ = static_cast<int>(cells(hi.x - lo.x)), ny_ = static_cast<int>(cells(hi.y - lo.y)),
  nz_ = static_cast<int>(cells(hi.z - lo.z));
  auto cell_of = [&](double coordinate, double origin, int axis_cells) {
    return std::clamp(static_cast<int>((coordinate - origin) / cell_), 0, axis_cells - 1);
  };
  std::vector<int> cell(points_.size());
  cell_start_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_ + 1, 0);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Vec3& p = points_[i].at;
    const int x = cell_of(p.x, lo_.x, nx_), y = cell_of(p.y, lo_.y, ny_),
              z = cell_of(p.z, lo_.z, nz_);
    cell[i] = (z * ny_ + y) * nx_ + x;
    ++cell_start_[cell[i] + 1];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  // The points stored cell by cell (each cell's in their first order): a support walks
  // memory in order instead of jumping through an index (on a brain surface the walk cost more
  // than the jets).
  std::vector<Point> by_cell(points_.size());
  std::vector<char> border_by_cell(points_.size());
  std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const int k = fill[cell[i]]++;
    by_cell[k] = points_[i];
    border_by_cell[k] = on_border_[i];
  }
  points_ = std::move(by_cell);
  on_border_ = std::move(border_by_cell);
}

template <class Visit>
bool BlurredMeshModel::visit_within(const Vec3& p, double radius, Visit&& visit) const {
  auto range = [&](double coordinate, double origin, int cells) {
    const int lo = static_cast<int>(std::floor((coordinate - radius - origin) / cell_));
    const int hi = static_cast<int>(std::floor((coordinate + radius - origin) / cell_));
    return std::pair<int, int>{std::max(0, lo), std::min(cells - 1, hi)};
  };
  const auto [x0, x1] = range(p.x, lo_.x, nx_);
  const auto [y0, y1] = range(p.y, lo_.y, ny_);
  const auto [z0, z1] = range(p.z, lo_.z, nz_);
  const double r2 = radius * radius;
  for (int z = z0; z <= z1; ++z)
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const int c = (z * ny_ + y) * nx_ + x;
        for (int i = cell_start_[c]; i < cell_start_[c + 1]; ++i)
          if (sqrnorm(points_[i].at - p) <= r2 && !visit(i)) return false;
      }
  return true;
}

BlurredMeshModel::Support BlurredMeshModel::support(const Vec3& p, double radius) const {
  Support s;
  // An open support is no use to a jet: on a brain surface three quarters of the vertices
  // modelled met one, after collecting every point of it. The cells' order and each cell's
  // points are fixed: so is the jets' summation order, whatever the threads (sorting the
  // points took a tenth of ED on a brain surface).
  s.open = !visit_within(p, radius, [&](int i) {
    if (on_border_[i]) return false;
    s.points.push_back(i);
    return true;
  });
  if (s.open) s.points.clear();
  return s;
}

bool BlurredMeshModel::open_within(const Vec3& p, double radius) const {
  return !visit_within(p, radius, [&](int i) { return !on_border_[i]; });
}

BlurredMeshModel::Jet BlurredMeshModel::jet(const Vec3& x, const Mat3& inverse_covariance,
                                            const Support& s) const {
  Jet j;
  for (const int i : s.points) {
    const Point& q = points_[i];
    const Vec3 r = x - q.at;
    const Vec3 sr = mul(inverse_covariance, r);
    const double g = std::exp(-0.5 * dot(r, sr));
    j.gradient -= q.flux * g;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) j.hessian[a][b] += sr[a] * g * q.flux[b];
  }
  return j;
}

}  // namespace refine
