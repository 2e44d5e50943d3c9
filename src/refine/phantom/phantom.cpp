#include "refine/phantom/phantom.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/phantom/mesh_spoiling.h"
#include "refine/phantom/row_coverage.h"
#include "refine/phantom/torus.h"

namespace refine {
namespace {

using phantom_detail::random_convex_flips;
using phantom_detail::Rng;
using phantom_detail::RowCoverage;
using phantom_detail::sweep_rows;

// Separable Gaussian blur in place, sigma in voxels per axis, borders replicated.
void blur(Volume& v, const Vec3& sigma_vox) {
  const auto size = v.size();
  std::vector<float>& data = v.data();
  for (int axis = 0; axis < 3; ++axis) {
    const double s = sigma_vox[axis];
    if (s <= 0) continue;
    const int r = static_cast<int>(std::ceil(4 * s));
    std::vector<double> w(2 * r + 1);
    double sum = 0;
    for (int i = -r; i <= r; ++i) sum += w[i + r] = std::exp(-0.5 * i * i / (s * s));
    for (double& x : w) x /= sum;
    const int n = size[axis];
    const std::size_t stride =
        axis == 0 ? 1 : (axis == 1 ? size[0] : std::size_t(size[0]) * size[1]);
    const int o1 = axis == 0 ? size[1] : size[0];
    const int o2 = axis == 2 ? size[1] : size[2];
    std::vector<double> line(n);
    for (int b = 0; b < o2; ++b)
      for (int a = 0; a < o1; ++a) {
        std::size_t base;
        if (axis == 0)
          base = v.offset(0, a, b);
        else if (axis == 1)
          base = v.offset(a, 0, b);
        else
          base = v.offset(a, b, 0);
        for (int i = 0; i < n; ++i) line[i] = data[base + i * stride];
        for (int i = 0; i < n; ++i) {
          double acc = 0;
          for (int k = -r; k <= r; ++k) acc += w[k + r] * line[std::clamp(i + k, 0, n - 1)];
          data[base + i * stride] = static_cast<float>(acc);
        }
      }
  }
}

// Adds intensity * (fraction of each voxel inside e) to the voxels. Along grid axis 0 the
// chord of each sub-row through the quadric is exact; over axes 1 and 2 a midpoint rule.
// Each row accumulates in double and is added to the float voxels once (RowCoverage), so a
// 512^3 phantom needs no volume-sized double buffer.
void add_partial_volume(const PhantomSpec& spec, const Ellipsoid& e, std::vector<float>& voxels) {
  // Quadric in index space u: q(u) = (A u + b)^T M (A u + b) - 1 with A = D S, b = o - c,
  // M = R diag(1/a^2) R^T.
  Mat3 A{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) A[r][c] = spec.direction[r][c] * spec.spacing[c];
  Mat3 M{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double s = 0;
      for (int k = 0; k < 3; ++k)
        s += e.rotation[r][k] * e.rotation[c][k] / (e.semi_axes[k] * e.semi_axes[k]);
      M[r][c] = s;
    }
  const Vec3 b = spec.origin - e.centre;
  const Vec3 ax{A[0][0], A[1][0], A[2][0]};  // world step of one index along axis 0
  const Vec3 Max = mul(M, ax);
  const double qa = dot(ax, Max);
  const double row_end = spec.size[0] - 0.5;
  sweep_rows(spec.size, spec.subsamples, voxels, e.intensity,
             [&](double uy, double uz, RowCoverage& coverage, double w) {
               // Point on the sub-row at u_x = 0, in world relative to the centre.
               const Vec3 p0 = b + Vec3{A[0][1] * uy + A[0][2] * uz, A[1][1] * uy + A[1][2] * uz,
                                        A[2][1] * uy + A[2][2] * uz};
               const double qb = 2 * dot(p0, Max);
               const double qc = dot(p0, mul(M, p0)) - 1;
               const double disc = qb * qb - 4 * qa * qc;
               if (disc <= 0) return;
               const double sq = std::sqrt(disc);
               const double x0 = (-qb - sq) / (2 * qa), x1 = (-qb + sq) / (2 * qa);
               coverage.add(std::max(x0, -0.5), std::min(x1, row_end), w);
             });
}

// The finer rendering of render_phantom: at most this many times finer along an axis, and at
// most this many finer voxels in all (1 GB of floats, the only volume-sized buffer besides the
// result; beyond it none is rendered finer).
constexpr int kMaxSupersampling = 4;
constexpr double kMaxSupersampledVoxels = 268435456.0;

// The mean of each block of m[0] x m[1] x m[2] voxels of `fine`, on the grid of `spec`.
Volume block_average(const Volume& fine, const PhantomSpec& spec, const std::array<int, 3>& m) {
  Volume out(spec.size, spec.spacing, spec.origin, spec.direction);
  const double n = m[0] * m[1] * m[2];
  for (int k = 0; k < spec.size[2]; ++k)
    for (int j = 0; j < spec.size[1]; ++j)
      for (int i = 0; i < spec.size[0]; ++i) {
        double sum = 0;
        for (int c = 0; c < m[2]; ++c)
          for (int b = 0; b < m[1]; ++b)
            for (int a = 0; a < m[0]; ++a)
              sum += fine.data()[fine.offset(i * m[0] + a, j * m[1] + b, k * m[2] + c)];
        out.data()[out.offset(i, j, k)] = static_cast<float>(sum / n);
      }
  return out;
}

}  // namespace

PhantomSpec paper_sphere_spec() {
  PhantomSpec s;
  Ellipsoid e;
  e.centre = {49.5, 49.5, 49.5};  // the centre of the 100^3 grid
  e.semi_axes = {12.5, 12.5, 12.5};
  e.intensity = 100;
  s.objects.push_back(e);
  return s;
}

Volume render_phantom(const PhantomSpec& spec) {
  for (int a = 0; a < 3; ++a)
    if (spec.size[a] < 2 || spec.size[a] > 4096 || !(spec.spacing[a] > 0))
      throw InvalidParameter("phantom size must be 2..4096 per axis and spacing > 0");
  if (spec.subsamples < 1 || spec.subsamples > 64)
    throw InvalidParameter("phantom subsamples must be 1..64");
  const Vec3& axes = spec.psf_sigma_axes_mm;
  const Vec3 psf = axes.x > 0 || axes.y > 0 || axes.z > 0
                       ? axes
                       : Vec3{spec.psf_sigma_mm, spec.psf_sigma_mm, spec.psf_sigma_mm};
  // A scanner blurs the object before its detectors integrate it over their voxels. A narrow
  // Gaussian applied to the voxels afterwards cannot do that: it leaves the partial-volume
  // image's dependence on where the edge falls within a voxel (up to 7 % of the contrast at
  // 0.56 voxel, 1.3 % at 1.2; a sphere's pole half-way between 2.5 mm slices read 0.12 mm off).
  // Along an axis where the PSF is under two voxels the object is rendered m times finer (two
  // finer voxels of PSF at least, as far as kMaxSupersampling allows), blurred there, and
  // averaged back over each voxel.
  std::array<int, 3> m{1, 1, 1};
  for (int a = 0; a < 3; ++a) {
    const double s = psf[a] / spec.spacing[a];
    if (s > 0 && s < 2)
      m[a] = s <= 2.0 / kMaxSupersampling ? kMaxSupersampling : static_cast<int>(std::ceil(2 / s));
  }
  // Too many finer voxels: the voxels' own Gaussian on every axis, so that a scene is rendered
  // one way whatever its PSF's axes (a 512^3 phantom with PSF 1 would need 2^30).
  if (double(spec.size[0]) * m[0] * spec.size[1] * m[1] * spec.size[2] * m[2] >
      kMaxSupersampledVoxels)
    m = {1, 1, 1};
  PhantomSpec fine = spec;
  for (int a = 0; a < 3; ++a) {
    fine.size[a] = spec.size[a] * m[a];
    fine.spacing[a] = spec.spacing[a] / m[a];
  }
  // Fine voxel 0 lies in the first m of coarse voxel 0: at coarse index -1/2 + 1/(2m).
  Vec3 shift;
  for (int a = 0; a < 3; ++a) shift[a] = spec.spacing[a] * (-0.5 + 0.5 / m[a]);
  fine.origin = spec.origin + mul(spec.direction, shift);
  Volume v(fine.size, fine.spacing, fine.origin, fine.direction);
  std::fill(v.data().begin(), v.data().end(), 0.0f);
  for (const auto& e : spec.objects) add_partial_volume(fine, e, v.data());
  for (const auto& t : spec.tori) add_torus_partial_volume(fine, t, v.data());
  // Bias multiplies the object before the PSF blurs it, as a receive-coil sensitivity does; it
  // is a function of the coarse grid's index.
  const auto& size = fine.size;
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i) {
        const std::size_t o = v.offset(i, j, k);
        double value = spec.background + v.data()[o];
        if (spec.bias_amplitude != 0) {
          const double ci = (i + 0.5) / m[0] - 0.5, cj = (j + 0.5) / m[1] - 0.5;
          const double xi = ci / (spec.size[0] - 1), eta = cj / (spec.size[1] - 1);
          value *= 1 + spec.bias_amplitude * std::sin(M_PI * (2 * xi + eta - 1));
        }
        v.data()[o] = static_cast<float>(value);
      }
  if (psf.x > 0 || psf.y > 0 || psf.z > 0)
    blur(v, {psf.x / fine.spacing.x, psf.y / fine.spacing.y, psf.z / fine.spacing.z});
  if (m[0] * m[1] * m[2] > 1) v = block_average(v, spec, m);
  if (spec.noise_sigma > 0) {
    Rng rng(spec.seed);
    for (float& x : v.data()) x = static_cast<float>(x + spec.noise_sigma * rng.normal());
  }
  return v;
}

double signed_distance(const Ellipsoid& e, const Vec3& p) {
  // Into the ellipsoid's frame, sorted to e0 >= e1 >= e2 with a point in the first octant.
  const Vec3 local = mul_transposed(e.rotation, p - e.centre);
  std::array<std::pair<double, double>, 3> ax{{{e.semi_axes.x, std::abs(local.x)},
                                               {e.semi_axes.y, std::abs(local.y)},
                                               {e.semi_axes.z, std::abs(local.z)}}};
  std::sort(ax.begin(), ax.end(), [](auto a, auto b) { return a.first > b.first; });
  const double inside_value = (local.x * local.x) / (e.semi_axes.x * e.semi_axes.x) +
                              (local.y * local.y) / (e.semi_axes.y * e.semi_axes.y) +
                              (local.z * local.z) / (e.semi_axes.z * e.semi_axes.z);
  const double sign = inside_value < 1 ? -1.0 : 1.0;
  if (ax[0].first == ax[2].first) {  // sphere: closed form
    return norm(local) - ax[0].first;
  }
  // Closest point x_i = e_i^2 y_i / (t + e_i^2), with t the root of
  // F(t) = sum (e_i y_i / (t + e_i^2))^2 - 1 in (-e2^2, inf) (Eberly, "Distance from a point
  // to an ellipse, an ellipsoid, or a hyperellipsoid"). Bisection is slow but certain.
  const double e2min = ax[2].first * ax[2].first;
  auto F = [&](double t) {
    double s = 0;
    for (const auto& [a, y] : ax) {
      const double r = a * y / (t + a * a);
      s += r * r;
    }
    return s - 1;
  };
  double lo = -e2min, hi = ax[0].first * norm(local) + 1;
  for (int i = 0; i < 100 && F(hi) > 0; ++i) hi *= 2;
  // With y2 = 0 the root can lie below -e2^2; the closest point then leaves the plane.
  const bool off_plane = ax[2].second == 0 && F(lo + 1e-9 * e2min) < 0;
  Vec3 x;
  if (!off_plane) {
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (mid == lo || mid == hi) break;
      (F(mid) > 0 ? lo : hi) = mid;
    }
    const double t = 0.5 * (lo + hi);
    for (int i = 0; i < 3; ++i)
      x[i] = ax[i].first * ax[i].first * ax[i].second / (t + ax[i].first * ax[i].first);
  } else {
    // t = -e2^2 exactly.
    double s = 0;
    for (int i = 0; i < 2; ++i) {
      const double a = ax[i].first;
      x[i] = a * a * ax[i].second / (a * a - e2min);
      s += (x[i] / a) * (x[i] / a);
    }
    x[2] = ax[2].first * std::sqrt(std::max(0.0, 1 - s));
  }
  const Vec3 y{ax[0].second, ax[1].second, ax[2].second};
  return sign * norm(y - x);
}

Mesh initial_mesh(const Ellipsoid& e, const InitialMeshSpec& spec) {
  if (spec.subdivisions < 0 || spec.subdivisions > 8)
    throw InvalidParameter("initial mesh subdivisions must be 0..8");
  // Icosahedron, then 1-to-4 subdivision on the unit sphere.
  const double t = (1 + std::sqrt(5.0)) / 2;
  TriangleSoup m;
  m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : m.positions) p = normalized(p);
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < spec.subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.positions.push_back(normalized(m.positions[a] + m.positions[b]));
      return mid[key] = static_cast<int>(m.positions.size()) - 1;
    };
    std::vector<Triangle> next;
    for (const auto& tr : m.triangles) {
      const int ab = midpoint(tr[0], tr[1]), bc = midpoint(tr[1], tr[2]),
                ca = midpoint(tr[2], tr[0]);
      next.push_back({tr[0], ab, ca});
      next.push_back({tr[1], bc, ab});
      next.push_back({tr[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  Rng rng(spec.seed);
  random_convex_flips(m, spec.flip_fraction, rng);
  const double edge = 1.1 / std::pow(2.0, spec.subdivisions);  // unit-sphere edge length
  // Tangential jitter on the unit sphere; a vertex whose jitter folds a triangle over keeps
  // its place, so that the mesh is poor but a valid embedded surface.
  const std::vector<Vec3> regular = m.positions;
  for (auto& u : m.positions) {
    Vec3 a = normalized(cross(u, std::abs(u.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0}));
    Vec3 b = cross(u, a);
    const double r1 = (2 * rng.uniform() - 1) * spec.tangential_jitter * edge;
    const double r2 = (2 * rng.uniform() - 1) * spec.tangential_jitter * edge;
    u = normalized(u + a * r1 + b * r2);
  }
  for (int round = 0; round < 10; ++round) {
    const auto folded = folded_triangles(Mesh::from_soup(m, "the sphere phantom's mesh"));
    bool any = false;
    for (std::size_t f = 0; f < folded.size(); ++f) {
      // On the unit sphere a triangle facing inward is folded, whatever its neighbours do.
      const Triangle& tr = m.triangles[f];
      const Vec3 n =
          cross(m.positions[tr[1]] - m.positions[tr[0]], m.positions[tr[2]] - m.positions[tr[0]]);
      if (!folded[f] && dot(n, m.positions[tr[0]]) > 0) continue;
      any = true;
      for (int c : tr) m.positions[c] = regular[c];
    }
    if (!any) break;
  }
  for (auto& u : m.positions) {
    const Vec3 local{u.x * e.semi_axes.x, u.y * e.semi_axes.y, u.z * e.semi_axes.z};
    const Vec3 normal_local = normalized({local.x / (e.semi_axes.x * e.semi_axes.x),
                                          local.y / (e.semi_axes.y * e.semi_axes.y),
                                          local.z / (e.semi_axes.z * e.semi_axes.z)});
    // Smooth low-order pattern plus noise, clamped to [-1, 1]: |offset| <= D by construction.
    const double smooth = std::sin(3 * u.x + 1) * std::cos(2 * u.y) + 0.5 * u.z;
    const double f = std::clamp(0.7 * smooth + 0.3 * (2 * rng.uniform() - 1), -1.0, 1.0);
    const Vec3 moved = local + normal_local * (f * spec.max_deviation_mm);
    u = e.centre + mul(e.rotation, moved);
  }
  return Mesh::from_soup(m, "the sphere phantom's mesh");
}

}  // namespace refine
