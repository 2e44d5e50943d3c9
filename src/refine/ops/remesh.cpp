#include "refine/ops/remesh.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/triangle_index.h"
#include "refine/ops/edge_collapse.h"
#include "refine/ops/handle_cut.h"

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
    if (is_hub(m, a) || is_hub(m, b)) continue;
    const VH v = m.split(e, (m.point(a) + m.point(b)) * 0.5);
    m.reset_vertex_state(v);
    m.set_on_scan_cap(v, m.on_scan_cap(a) && m.on_scan_cap(b));
    m.property(target, v) = t;
    ++splits;
  }
  return splits;
}

// A collapse RM makes: the end that goes (from(h)), where the kept end goes, and whether it
// stays where it is (then its edge state holds).
struct CollapseChoice {
  HH h;
  Vec3 at;
  bool kept_stays;
};

// Tries the ways a short edge may collapse, in order, and returns the first that passes every
// guard. The cheap geometric guards come before the link condition (OpenMesh's
// is_collapse_ok, which marks both rings: most of RM's time on an iso-surface's million
// edges), which comes before the crossing test; all are pure tests of the mesh as it is, so
// the order decides nothing but the cost.
//
// Two inner ends meet half way, but an inner end of valence 3 (not a tip:
// is_removable_valence_three) first merges into the other, which stays: its three triangles
// then become the one over its neighbours, as they were before it, while half way would
// stretch the kept end's edges by half the short one (over RM's split threshold next to edges
// of the target's length, so the vertex was kept: the centroid of a triangle, where its own
// triangles' smallest angle is 30 degrees at best, blocked a 30-degree target for cycles on
// the bench's 512^3 scene). An inner end merges into a boundary end, which
// stays where it is, so that the boundary keeps its place; along the boundary, the end where it
// runs straighter merges into the other, which stays, unless it is a corner (the boundary turns
// there by more than kMaxBoundaryBendRad) or a scan cap's vertex: short boundary edges left their
// triangles needles that nothing mended (a decimated ch2 surface's open rims, edges of 1.5 mm for a
// target of 11). An inner edge between two boundary vertices would pinch the surface: it does
// not collapse.
class ShortEdgeCollapse {
 public:
  ShortEdgeCollapse(Mesh& m, const CollapseGuards& guards, TriangleIndex* index)
      : m_(m), guards_(guards), index_(index) {}

  bool choose(HH h, CollapseChoice& chosen) {
    crossed_ = false;
    const VH a = m_.from_vertex_handle(h), b = m_.to_vertex_handle(h);
    const HH opposite = m_.opposite_halfedge_handle(h);
    const bool boundary_a = m_.is_boundary(a), boundary_b = m_.is_boundary(b);
    if (!boundary_a && !boundary_b) {
      for (const HH g : {h, opposite})
        if (is_removable_valence_three(m_, m_.from_vertex_handle(g)) &&
            merges(g, m_.point(m_.to_vertex_handle(g)), chosen))
          return true;
      // Half way: the guards' geometry is the same from either end, and the half-edge is the
      // first of the two that passes the link condition.
      const Vec3 mid = (m_.point(a) + m_.point(b)) * 0.5;
      if (!collapse_keeps_geometry(m_, h, mid, guards_)) return false;
      for (const HH g : {h, opposite})
        if (collapse_keeps_manifold(m_, g)) return passes_crossing_test({g, mid, false}, chosen);
      return false;
    }
    if (m_.is_boundary(m_.edge_handle(h))) {
      HH order[2] = {h, opposite};
      if (boundary_bend(m_, b) < boundary_bend(m_, a)) std::swap(order[0], order[1]);
      for (const HH g : order) {
        const VH goes = m_.from_vertex_handle(g);
        if (m_.on_scan_cap(goes) || !(boundary_bend(m_, goes) < kMaxBoundaryBendRad)) continue;
        if (merges(g, m_.point(m_.to_vertex_handle(g)), chosen)) return true;
      }
      return false;
    }
    if (boundary_a != boundary_b) {
      const HH g = boundary_b ? h : opposite;
      return merges(g, m_.point(m_.to_vertex_handle(g)), chosen);
    }
    return false;
  }

  // Whether the last choose() was refused by the crossing test somewhere.
  bool crossed() const { return crossed_; }

 private:
  // from(g) merges into to(g), which stays at `at`.
  bool merges(HH g, const Vec3& at, CollapseChoice& chosen) {
    return collapse_keeps_geometry(m_, g, at, guards_) && collapse_keeps_manifold(m_, g) &&
           passes_crossing_test({g, at, true}, chosen);
  }

  bool passes_crossing_test(const CollapseChoice& c, CollapseChoice& chosen) {
    if (index_ && collapse_crosses(m_, c.h, c.at, *index_)) {
      crossed_ = true;
      return false;
    }
    chosen = c;
    return true;
  }

  Mesh& m_;
  const CollapseGuards guards_;
  TriangleIndex* index_;
  bool crossed_ = false;
};

int collapse_short_edges(Mesh& m, TargetProperty target, const RemeshParams& p,
                         TriangleIndex* index, int* refused_crossing) {
  int collapses = 0;
  const std::size_t n_edges = m.n_edges();
  for (std::size_t i = 0; i < n_edges; ++i) {
    const auto e = m.edge_handle(static_cast<int>(i));
    if (m.status(e).deleted()) continue;
    const HH h = m.halfedge_handle(e, 0);
    const double t = edge_target(m, target, h);
    if (edge_length(m, e) >= 4.0 / 5.0 * t) continue;
    if (is_hub(m, m.from_vertex_handle(h)) || is_hub(m, m.to_vertex_handle(h))) continue;
    ShortEdgeCollapse collapse(m, {4.0 / 3.0 * t, p.max_normal_change_deg, p.min_q_area}, index);
    CollapseChoice chosen;
    if (!collapse.choose(h, chosen)) {
      if (collapse.crossed()) ++*refused_crossing;
      continue;
    }
    // Half way between a cap and the surface is neither in the cap's plane nor on the edge.
    const VH goes = m.from_vertex_handle(chosen.h), kept_before = m.to_vertex_handle(chosen.h);
    const bool on_cap = chosen.kept_stays ? m.on_scan_cap(kept_before)
                                          : m.on_scan_cap(kept_before) && m.on_scan_cap(goes);
    const VH kept = collapse_edge(m, chosen.h, chosen.at, index);
    if (!chosen.kept_stays) m.reset_vertex_state(kept);  // moved: what ED found no longer holds
    m.set_on_scan_cap(kept, on_cap);
    m.property(target, kept) = t;
    ++collapses;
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
  std::unique_ptr<TriangleIndex> index;
  if (params.prevent_crossings)
    index = std::make_unique<TriangleIndex>(m.positions(), m.triangles());
  if (params.max_handle_perimeter_mm > 0) {
    std::vector<char> at;
    if (params.cut_handles_at_angles_under_deg > 0)
      at = corners_of_triangles_under(m, params.cut_handles_at_angles_under_deg);
    const HandleCutStats cut = cut_thin_handles(m, params.max_handle_perimeter_mm, index.get(),
                                                at.empty() ? nullptr : &at);
    for (const auto& [copy, original] : cut.copies)
      m.property(target, VH(copy)) = m.property(target, VH(original));
    s.handles_cut = cut.cut;
  }
  s.collapses = collapse_short_edges(m, target, params, index.get(), &s.refused_crossing);
  m.garbage_collection();
  m.remove_property(target);
  s.vertices_after = static_cast<int>(mesh.n_vertices());
  return s;
}

}  // namespace refine
