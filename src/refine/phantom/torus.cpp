#include "refine/phantom/torus.h"

#include <algorithm>
#include <cmath>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/phantom/mesh_spoiling.h"
#include "refine/phantom/row_coverage.h"

namespace refine {
namespace {

using phantom_detail::random_convex_flips;
using phantom_detail::Rng;
using phantom_detail::RowCoverage;
using phantom_detail::sweep_rows;

double local_distance(const Torus& t, const Vec3& local) {
  const double q = std::hypot(local.x, local.y) - t.major_radius;
  return std::hypot(q, local.z) - t.minor_radius;
}

}  // namespace

double signed_distance(const Torus& t, const Vec3& p) {
  return local_distance(t, mul_transposed(t.rotation, p - t.centre));
}

void add_torus_partial_volume(const PhantomSpec& spec, const Torus& t, std::vector<float>& voxels) {
  if (!(t.minor_radius > 0 && t.major_radius > t.minor_radius))
    throw InvalidParameter("torus radii must satisfy major > minor > 0");
  // Volume::index_to_world without a voxel buffer (the grid may be a finer rendering's).
  const auto index_to_world = [&spec](const Vec3& u) {
    return spec.origin + mul(spec.direction, Vec3{u.x * spec.spacing.x, u.y * spec.spacing.y,
                                                  u.z * spec.spacing.z});
  };
  const double row_end = spec.size[0] - 0.5;
  const double bound = t.major_radius + t.minor_radius;
  // Bracketing step along a row: a chord shorter than this (a grazing sub-row) is missed,
  // which moves no edge measurably.
  const double step = std::min(0.5, 0.25 * t.minor_radius / spec.spacing.x);
  sweep_rows(spec.size, spec.subsamples, voxels, t.intensity,
             [&](double uy, double uz, RowCoverage& coverage, double w) {
               const Vec3 p0 = mul_transposed(t.rotation, index_to_world({0, uy, uz}) - t.centre);
               const Vec3 dx = mul_transposed(
                   t.rotation, index_to_world({1, uy, uz}) - index_to_world({0, uy, uz}));
               // Only the part of the row inside the bounding sphere can meet the torus.
               const double a = dot(dx, dx), b = dot(p0, dx), c = dot(p0, p0) - bound * bound;
               const double disc = b * b - a * c;
               if (disc <= 0) return;
               const double lo = std::max(-0.5, (-b - std::sqrt(disc)) / a);
               const double hi = std::min(row_end, (-b + std::sqrt(disc)) / a);
               if (hi <= lo) return;
               auto f = [&](double x) { return local_distance(t, p0 + dx * x); };
               auto root = [&](double x0, double x1) {
                 double f0 = f(x0);
                 for (int it = 0; it < 60 && x1 - x0 > 1e-12; ++it) {
                   const double m = 0.5 * (x0 + x1);
                   const double fm = f(m);
                   if ((fm < 0) == (f0 < 0))
                     x0 = m, f0 = fm;
                   else
                     x1 = m;
                 }
                 return 0.5 * (x0 + x1);
               };
               double x_prev = lo, f_prev = f(lo);
               double enter = f_prev < 0 ? lo : NAN;
               const int steps = static_cast<int>(std::ceil((hi - lo) / step));
               for (int s = 1; s <= steps; ++s) {
                 const double x = s == steps ? hi : lo + s * step;
                 const double fx = f(x);
                 if (f_prev >= 0 && fx < 0) enter = root(x_prev, x);
                 if (f_prev < 0 && fx >= 0) coverage.add(enter, root(x_prev, x), w);
                 x_prev = x;
                 f_prev = fx;
               }
               if (f_prev < 0) coverage.add(enter, hi, w);
             });
}

Mesh initial_mesh(const Torus& t, const InitialMeshSpec& spec) {
  if (spec.subdivisions < 1 || spec.subdivisions > 8)
    throw InvalidParameter("initial torus mesh subdivisions must be 1..8");
  if (!(spec.max_deviation_mm < t.minor_radius))
    throw InvalidParameter("initial torus mesh: D must be smaller than the tube radius");
  const int nv = 6 << (spec.subdivisions - 1);  // around the tube
  const int nu = std::max(3, static_cast<int>(std::lround(nv * t.major_radius / t.minor_radius)));
  TriangleSoup m;
  std::vector<std::pair<double, double>> uv;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) uv.emplace_back(2 * M_PI * i / nu, 2 * M_PI * j / nv);
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      // Outward orientation: d/du x d/dv points away from the tube's centre circle.
      if ((i + j) % 2 == 0) {
        m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      } else {
        m.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
        m.triangles.push_back({id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
      }
    }
  const double R = t.major_radius, r = t.minor_radius;
  auto surface = [&](double u, double v) {
    return Vec3{(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                r * std::sin(v)};
  };
  for (const auto& [u, v] : uv) m.positions.push_back(surface(u, v));
  Rng rng(spec.seed);
  random_convex_flips(m, spec.flip_fraction, rng);
  // Tangential jitter in (u, v); vertices of triangles it folds keep their place.
  const auto regular_uv = uv;
  for (auto& [u, v] : uv) {
    u += (2 * rng.uniform() - 1) * spec.tangential_jitter * 2 * M_PI / nu;
    v += (2 * rng.uniform() - 1) * spec.tangential_jitter * 2 * M_PI / nv;
  }
  for (int round = 0; round < 10; ++round) {
    for (std::size_t i = 0; i < uv.size(); ++i) m.positions[i] = surface(uv[i].first, uv[i].second);
    const auto folded = folded_triangles(Mesh::from_soup(m, "the torus phantom's mesh"));
    bool any = false;
    for (std::size_t f = 0; f < folded.size(); ++f) {
      if (!folded[f]) continue;
      any = true;
      for (int c : m.triangles[f]) uv[c] = regular_uv[c];
    }
    if (!any) break;
  }
  for (std::size_t i = 0; i < uv.size(); ++i) {
    const auto [u, v] = uv[i];
    const Vec3 normal{std::cos(u) * std::cos(v), std::sin(u) * std::cos(v), std::sin(v)};
    // Along the normal the distance to the torus is exactly the offset, so |d| <= D.
    const double smooth = std::sin(3 * u + 1) * std::cos(2 * v);
    const double f = std::clamp(0.7 * smooth + 0.3 * (2 * rng.uniform() - 1), -1.0, 1.0);
    m.positions[i] =
        t.centre + mul(t.rotation, surface(u, v) + normal * (f * spec.max_deviation_mm));
  }
  return Mesh::from_soup(m, "the torus phantom's mesh");
}

}  // namespace refine
