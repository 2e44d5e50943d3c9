#include "refine/ops/remesh.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "refine/core/errors.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/quality/quality.h"

namespace refine {
namespace {

using VH = VertexHandle;
using HH = HalfedgeHandle;

double edge_length(const Mesh& m, EdgeHandle e) {
  const HH h = m.halfedge_handle(e, 0);
  return norm(m.point(m.to_vertex_handle(h)) - m.point(m.from_vertex_handle(h)));
}

// Per-vertex target edge lengths (a vertex property); an edge's target is its ends' smaller.
using TargetProperty = OpenMesh::VPropHandleT<double>;

double edge_target(const Mesh& m, TargetProperty target, HH h) {
  return std::min(m.property(target, m.from_vertex_handle(h)),
                  m.property(target, m.to_vertex_handle(h)));
}

int split_long_edges(Mesh& m, TargetProperty target) {
  int splits = 0;
  // Edges added by a split are not revisited in this sweep; they are below the threshold
  // unless the original was over twice as long, which the next pass handles.
  const std::size_t n_edges = m.n_edges();
  for (std::size_t i = 0; i < n_edges; ++i) {
    const auto e = m.edge_handle(static_cast<int>(i));
    const HH h = m.halfedge_handle(e, 0);
    const double t = edge_target(m, target, h);
    if (m.status(e).deleted() || edge_length(m, e) <= 4.0 / 3.0 * t) continue;
    const VH a = m.from_vertex_handle(h), b = m.to_vertex_handle(h);
    const VH v = m.split(e, (m.point(a) + m.point(b)) * 0.5);
    m.reset_vertex_state(v);
    m.set_on_scan_cap(v, m.on_scan_cap(a) && m.on_scan_cap(b));
    m.property(target, v) = t;
    ++splits;
  }
  return splits;
}

// Would collapsing h (from -> to, both moved to `target`) keep every surviving triangle
// around the two vertices sound?
bool collapse_keeps_geometry(const Mesh& m, HH h, const Vec3& target, double high,
                             const RemeshParams& p) {
  const VH from = m.from_vertex_handle(h), to = m.to_vertex_handle(h);
  const auto f_left = m.face_handle(h), f_right = m.face_handle(m.opposite_halfedge_handle(h));
  const double min_cos = std::cos(p.max_normal_change_deg * M_PI / 180.0);
  double worst_before = 1, worst_after = 1;
  for (const VH v : {from, to}) {
    // New edges from the merged vertex: not longer than the split threshold.
    for (const VH w : m.vv_range(v))
      if (w != from && w != to && norm(m.point(w) - target) > high) return false;
    for (const auto f : m.vf_range(v)) {
      if (f == f_left || f == f_right) continue;
      Vec3 before[3], after[3];
      int k = 0;
      for (const VH c : m.fv_range(f)) {
        before[k] = m.point(c);
        after[k] = c == from || c == to ? target : before[k];
        ++k;
      }
      const Vec3 n0 = cross(before[1] - before[0], before[2] - before[0]);
      const Vec3 n1 = cross(after[1] - after[0], after[2] - after[0]);
      if (!(norm(n1) > 0) || dot(normalized(n0), normalized(n1)) < min_cos) return false;
      worst_before =
          std::min(worst_before, triangle_quality(before[0], before[1], before[2]).q_area);
      worst_after = std::min(worst_after, triangle_quality(after[0], after[1], after[2]).q_area);
    }
  }
  for (const auto f : {f_left, f_right}) {
    if (!f.is_valid()) continue;
    Vec3 c[3];
    int k = 0;
    for (const VH v : m.fv_range(f)) c[k++] = m.point(v);
    worst_before = std::min(worst_before, triangle_quality(c[0], c[1], c[2]).q_area);
  }
  return worst_after >= std::min(p.min_q_area, worst_before);
}

// Would the triangles around the merged vertex, at `mid`, cross the rest of the mesh (a
// nearby sheet, a fold)? On a refusal the index is left as it was.
bool collapse_crosses(const Mesh& m, HH h, const Vec3& mid, TriangleIndex& index) {
  const VH from = m.from_vertex_handle(h), to = m.to_vertex_handle(h);
  std::vector<int> around;
  for (const VH v : {from, to})
    for (const auto f : m.vf_range(v)) around.push_back(f.idx());
  const Vec3 keep_from = index.position(from.idx()), keep_to = index.position(to.idx());
  index.move_vertex(from.idx(), mid);
  index.move_vertex(to.idx(), mid);
  const auto f_left = m.face_handle(h), f_right = m.face_handle(m.opposite_halfedge_handle(h));
  std::vector<Triangle> after;
  for (const VH v : {from, to})
    for (const auto f : m.vf_range(v)) {
      if (f == f_left || f == f_right) continue;
      Triangle t = m.triangle(f);
      for (int& c : t)
        if (c == from.idx()) c = to.idx();
      after.push_back(t);
    }
  const bool crosses = index.crosses_any(after, around);
  index.move_vertex(from.idx(), keep_from);
  index.move_vertex(to.idx(), keep_to);
  return crosses;
}

int collapse_short_edges(Mesh& m, TargetProperty target, const RemeshParams& p,
                         int* refused_crossing) {
  int collapses = 0;
  std::unique_ptr<TriangleIndex> index;
  if (p.prevent_crossings) {
    index = std::make_unique<TriangleIndex>(m.positions(), m.triangles());
  }
  const std::size_t n_edges = m.n_edges();
  for (std::size_t i = 0; i < n_edges; ++i) {
    const auto e = m.edge_handle(static_cast<int>(i));
    if (m.status(e).deleted() || m.is_boundary(e)) continue;
    HH h = m.halfedge_handle(e, 0);
    const double t = edge_target(m, target, h);
    if (edge_length(m, e) >= 4.0 / 5.0 * t) continue;
    const double high = 4.0 / 3.0 * t;
    if (m.is_boundary(m.from_vertex_handle(h)) || m.is_boundary(m.to_vertex_handle(h))) continue;
    const Vec3 mid = (m.point(m.from_vertex_handle(h)) + m.point(m.to_vertex_handle(h))) * 0.5;
    if (!m.is_collapse_ok(h)) {
      h = m.opposite_halfedge_handle(h);
      if (!m.is_collapse_ok(h)) continue;
    }
    if (!collapse_keeps_geometry(m, h, mid, high, p)) continue;
    if (index && collapse_crosses(m, h, mid, *index)) {
      ++*refused_crossing;
      continue;
    }
    const VH kept = m.to_vertex_handle(h);
    const auto f_left = m.face_handle(h), f_right = m.face_handle(m.opposite_halfedge_handle(h));
    m.set_point(kept, mid);
    m.reset_vertex_state(kept);  // moved: what the last ED found there no longer holds
    // Half way between a cap and the surface is neither in the cap's plane nor on the edge.
    m.set_on_scan_cap(kept, m.on_scan_cap(kept) && m.on_scan_cap(m.from_vertex_handle(h)));
    m.property(target, kept) = t;
    m.collapse(h);
    ++collapses;
    if (index) {
      for (const auto f : {f_left, f_right})
        if (f.is_valid()) index->remove(f.idx());
      index->move_vertex(kept.idx(), mid);
      for (const auto f : m.vf_range(kept)) index->replace(f.idx(), m.triangle(f));
    }
  }
  return collapses;
}

}  // namespace

double mean_edge_length(const Mesh& mesh) {
  double sum = 0;
  for (const EdgeHandle e : mesh.edges()) sum += edge_length(mesh, e);
  return mesh.n_edges() ? sum / static_cast<double>(mesh.n_edges()) : 0;
}

std::vector<double> adaptive_edge_targets(const Mesh& mesh, const RemeshParams& params) {
  const std::vector<Vec3> normal = vertex_normals(mesh);
  std::vector<double> target(mesh.n_vertices(), params.target_edge_mm);
  const double floor_mm = 0.25 * params.target_edge_mm;
  struct Ends {
    int a, b;
  };
  std::vector<Ends> edges;
  edges.reserve(mesh.n_edges());
  for (const EdgeHandle e : mesh.edges()) {
    const HH h = mesh.halfedge_handle(e, 0);
    edges.push_back({mesh.from_vertex_handle(h).idx(), mesh.to_vertex_handle(h).idx()});
  }
  for (const auto& e : edges) {
    const Vec3 d = mesh.position(e.b) - mesh.position(e.a);
    const double l2 = dot(d, d);
    if (!(l2 > 0)) continue;
    // Normal curvature along the edge: how fast the normal turns per unit length.
    const double kappa = std::abs(dot(normal[e.b] - normal[e.a], d)) / l2;
    if (!(kappa > 0)) continue;
    // A triangle strays farther than its edges: its centroid sits L^2 kappa / 6 off.
    const double allowed = std::max(floor_mm, std::sqrt(6 * params.max_deviation_mm / kappa));
    target[e.a] = std::min(target[e.a], allowed);
    target[e.b] = std::min(target[e.b], allowed);
  }
  // Graded sizing: the target may grow by at most a quarter of the distance between
  // neighbours, or the transition from small to large triangles leaves slivers.
  for (int pass = 0; pass < 50; ++pass) {
    bool changed = false;
    for (const auto& e : edges) {
      const double l = norm(mesh.position(e.b) - mesh.position(e.a));
      for (const auto& [from, to] : {std::pair{e.a, e.b}, std::pair{e.b, e.a}}) {
        const double bound = target[from] + 0.25 * l;
        if (target[to] > bound * (1 + 1e-12)) {
          target[to] = bound;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  return target;
}

RemeshStats remesh_resolution(Mesh& mesh, const RemeshParams& params) {
  if (!(params.target_edge_mm > 0) || !std::isfinite(params.target_edge_mm))
    throw InvalidParameter("remeshing needs a target edge length > 0");
  RemeshStats s;
  s.vertices_before = static_cast<int>(mesh.n_vertices());
  Mesh& m = mesh;
  TargetProperty target;
  m.add_property(target);
  const std::vector<double> targets =
      params.max_deviation_mm > 0 ? adaptive_edge_targets(mesh, params)
                                  : std::vector<double>(mesh.n_vertices(), params.target_edge_mm);
  for (auto v : m.vertices()) m.property(target, v) = targets[v.idx()];
  s.splits = split_long_edges(m, target);
  s.collapses = collapse_short_edges(m, target, params, &s.refused_crossing);
  m.garbage_collection();
  m.remove_property(target);
  s.vertices_after = static_cast<int>(mesh.n_vertices());
  return s;
}

}  // namespace refine
