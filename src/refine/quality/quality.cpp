#include "refine/quality/quality.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <new>
#include <utility>
#include <vector>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh.h"

namespace refine {
namespace {

// Leaves the values uninitialised: each array below is filled at once on the run's threads,
// which fault its pages in too (zeroed first, on one thread, the arrays of 5M triangles took a
// second of every full measurement).
template <typename T>
struct Uninitialised : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = Uninitialised<U>;
  };
  Uninitialised() = default;
  template <typename U>
  Uninitialised(const Uninitialised<U>&) {}
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
using Values = std::vector<double, Uninitialised<double>>;

double angle_between(const Vec3& u, const Vec3& v) {
  // atan2 of |u x v| and u.v stays accurate for angles near 0 and 180 degrees.
  return std::atan2(norm(cross(u, v)), dot(u, v));
}

// The corner angles (radians) at a, b and c of the triangle with sides ab = b - a, bc = c - b,
// ca = a - c, none of zero length.
std::array<double, 3> corner_angles(const Vec3& ab, const Vec3& bc, const Vec3& ca) {
  return {angle_between(ab, -ca), angle_between(bc, -ab), angle_between(ca, -bc)};
}

// Every edge's length, in the order of `edges`.
Values edge_lengths(const Mesh& mesh, const std::vector<EdgeHandle>& edges, int threads) {
  Values lengths(edges.size());
  parallel_for(edges.size(), threads, [&](std::size_t i) {
    const HalfedgeHandle h = mesh.halfedge_handle(edges[i], 0);
    lengths[i] =
        norm(mesh.point(mesh.to_vertex_handle(h)) - mesh.point(mesh.from_vertex_handle(h)));
  });
  return lengths;
}

// The mean (summed in index order, so that it does not depend on the thread count), smallest
// and largest value; no percentile.
Statistic mean_and_extremes(const Values& values) {
  Statistic s;
  if (values.empty()) return s;
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  s.min = *lo;
  s.max = *hi;
  return s;
}

Statistic summarize(Values values) {
  Statistic s = mean_and_extremes(values);
  if (values.empty()) return s;
  // The same order statistic a full sort would give, in linear time.
  const auto p5 =
      values.begin() + static_cast<std::ptrdiff_t>(0.05 * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), p5, values.end());
  s.p5 = *p5;
  return s;
}

}  // namespace

double q_area(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  const double l2 = sqrnorm(ab) + sqrnorm(bc) + sqrnorm(ca);
  const double area = 0.5 * norm(cross(ab, -ca));
  return l2 > 0 ? 4 * std::sqrt(3.0) * area / l2 : 0;
}

double smallest_angle_deg(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  if (sqrnorm(ab) == 0 || sqrnorm(bc) == 0 || sqrnorm(ca) == 0) return 0;
  const auto [A, B, C] = corner_angles(ab, bc, ca);
  return std::min({A, B, C}) * 180 / M_PI;
}

TriangleQuality triangle_quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  TriangleQuality q;
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  q.q_area = q_area(a, b, c);
  const double la = norm(ab), lb = norm(bc), lc = norm(ca);
  const double lmax = std::max({la, lb, lc});
  q.q_length = lmax > 0 ? std::min({la, lb, lc}) / lmax : 0;
  if (la == 0 || lb == 0 || lc == 0) {
    q.max_angle_deg = 180;
    return q;
  }
  const auto [A, B, C] = corner_angles(ab, bc, ca);
  const double amin = std::min({A, B, C}), amax = std::max({A, B, C});
  q.min_angle_deg = amin * 180 / M_PI;
  q.max_angle_deg = amax * 180 / M_PI;
  q.q_angle = amax > 0 ? amin / amax : 0;
  return q;
}

MeshQuality measure_quality(const Mesh& mesh, int threads) {
  MeshQuality mq;
  // Per triangle, edge and vertex in parallel; every sum and histogram is then taken in index
  // order, so the result does not depend on the thread count.
  // The live elements only (a mesh may hold deleted ones until its garbage collection).
  const std::vector<FaceHandle> faces(mesh.faces().begin(), mesh.faces().end());
  const std::vector<EdgeHandle> edges(mesh.edges().begin(), mesh.edges().end());
  const std::vector<VertexHandle> vertices(mesh.vertices().begin(), mesh.vertices().end());
  const std::size_t nf = faces.size(), nv = vertices.size();
  Values qa(nf), qg(nf), ql(nf), mn(nf), mx(nf);
  std::vector<int> valence(nv);
  parallel_for(nf, threads, [&](std::size_t i) {
    const Triangle t = mesh.triangle(faces[i]);
    const auto q = triangle_quality(mesh.position(t[0]), mesh.position(t[1]), mesh.position(t[2]));
    qa[i] = q.q_area, qg[i] = q.q_angle, ql[i] = q.q_length;
    mn[i] = q.min_angle_deg, mx[i] = q.max_angle_deg;
  });
  Values lengths = edge_lengths(mesh, edges, threads);
  parallel_for(nv, threads,
               [&](std::size_t i) { valence[i] = static_cast<int>(mesh.valence(vertices[i])); });
  for (double q : qa) ++mq.q_area_histogram[std::clamp(static_cast<int>(q * 10), 0, 9)];
  for (int v : valence) ++mq.valence_histogram[v];
  mq.q_area = summarize(std::move(qa));
  mq.q_angle = summarize(std::move(qg));
  mq.q_length = summarize(std::move(ql));
  mq.min_angle_deg = summarize(std::move(mn));
  mq.max_angle_deg = summarize(std::move(mx));
  mq.edge_mm = summarize(std::move(lengths));
  return mq;
}

RowQuality measure_row_quality(const Mesh& mesh, int threads) {
  const std::vector<FaceHandle> faces(mesh.faces().begin(), mesh.faces().end());
  const std::vector<EdgeHandle> edges(mesh.edges().begin(), mesh.edges().end());
  const std::size_t nf = faces.size();
  Values qa(nf), mn(nf);
  parallel_for(nf, threads, [&](std::size_t i) {
    const Triangle t = mesh.triangle(faces[i]);
    const Vec3 &a = mesh.position(t[0]), &b = mesh.position(t[1]), &c = mesh.position(t[2]);
    qa[i] = q_area(a, b, c);
    mn[i] = smallest_angle_deg(a, b, c);
  });
  const Statistic q = mean_and_extremes(qa), angle = mean_and_extremes(mn),
                  edge = mean_and_extremes(edge_lengths(mesh, edges, threads));
  RowQuality r;
  r.mean_q_area = q.mean;
  r.min_q_area = q.min;
  r.mean_min_angle_deg = angle.mean;
  r.min_angle_deg = angle.min;
  r.mean_edge_mm = edge.mean;
  return r;
}

}  // namespace refine
