#include "refine/ops/edge_collapse.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "refine/mesh/surface_grid.h"
#include "refine/mesh/triangle_index.h"
#include "refine/quality/quality.h"

namespace refine {

using VH = VertexHandle;
using HH = HalfedgeHandle;

namespace {

// OpenMesh's valence walks the whole ring (a fan pole's 100,000 edges); these tests need to
// count no further than k + 1.
bool valence_at_most(const Mesh& m, VH v, int k) {
  int neighbours = 0;
  for (auto it = m.cvv_iter(v); it.is_valid(); ++it)
    if (++neighbours > k) return false;
  return true;
}

}  // namespace

bool is_hub(const Mesh& m, VH v) {
  return !valence_at_most(m, v, kHubValence - 1);
}

bool collapse_keeps_manifold(Mesh& m, HH h) {
  // The two opposite corners first: they cost a few steps, the link condition both rings.
  for (const HH side : {h, m.opposite_halfedge_handle(h)}) {
    if (m.is_boundary(side)) continue;
    const VH opposite = m.to_vertex_handle(m.next_halfedge_handle(side));
    if (valence_at_most(m, opposite, m.is_boundary(opposite) ? 2 : 3)) return false;
  }
  return m.is_collapse_ok(h);
}

bool is_removable_valence_three(const Mesh& m, VH v) {
  if (m.is_boundary(v)) return false;
  Vec3 c[3];
  int k = 0;
  for (auto it = m.cvv_iter(v); it.is_valid(); ++it) {
    if (k == 3) return false;
    c[k++] = m.point(*it);
  }
  if (k != 3) return false;
  const Vec3 n = cross(c[1] - c[0], c[2] - c[0]);
  if (!(norm(n) > 0)) return false;
  const double longest = std::max({norm(c[1] - c[0]), norm(c[2] - c[1]), norm(c[0] - c[2])});
  return std::abs(dot(m.point(v) - c[0], normalized(n))) <= kMaxValenceThreeHeight * longest;
}

std::pair<VH, VH> boundary_neighbours(const Mesh& m, VH v) {
  const HH out = m.halfedge_handle(v);  // OpenMesh: a boundary vertex's is a boundary halfedge
  return {m.to_vertex_handle(out), m.from_vertex_handle(m.prev_halfedge_handle(out))};
}

double boundary_bend(const Mesh& m, VH v) {
  if (!m.is_boundary(v)) return 0;
  const auto [next_vertex, prev_vertex] = boundary_neighbours(m, v);
  const Vec3 next = m.point(next_vertex), prev = m.point(prev_vertex);
  const Vec3 a = m.point(v) - prev, b = next - m.point(v);
  if (!(norm(a) > 0) || !(norm(b) > 0)) return 0;
  return std::acos(std::clamp(dot(normalized(a), normalized(b)), -1.0, 1.0));
}

bool collapse_keeps_geometry(const Mesh& m, HH h, const Vec3& target,
                             const CollapseGuards& guards) {
  const VH from = m.from_vertex_handle(h), to = m.to_vertex_handle(h);
  const auto f_left = m.face_handle(h), f_right = m.face_handle(m.opposite_halfedge_handle(h));
  const double min_cos = std::cos(guards.max_normal_change_deg * M_PI / 180.0);
  double worst_before = 1, worst_after = 1;
  for (const VH v : {from, to}) {
    for (const VH w : m.vv_range(v))
      if (w != from && w != to && norm(m.point(w) - target) > guards.max_edge_mm) return false;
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
      worst_before = std::min(worst_before, q_area(before[0], before[1], before[2]));
      worst_after = std::min(worst_after, q_area(after[0], after[1], after[2]));
    }
  }
  for (const auto f : {f_left, f_right}) {
    if (!f.is_valid()) continue;
    Vec3 c[3];
    int k = 0;
    for (const VH v : m.fv_range(f)) c[k++] = m.point(v);
    worst_before = std::min(worst_before, q_area(c[0], c[1], c[2]));
  }
  return worst_after >= std::min(guards.min_q_area, worst_before);
}

bool collapse_crosses(const Mesh& m, HH h, const Vec3& target, TriangleIndex& index) {
  const VH from = m.from_vertex_handle(h), to = m.to_vertex_handle(h);
  std::vector<int> around;
  for (const VH v : {from, to})
    for (const auto f : m.vf_range(v)) around.push_back(f.idx());
  const Vec3 keep_from = index.position(from.idx()), keep_to = index.position(to.idx());
  index.move_vertex(from.idx(), target);
  index.move_vertex(to.idx(), target);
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

VH collapse_edge(Mesh& m, HH h, const Vec3& target, TriangleIndex* index) {
  const VH kept = m.to_vertex_handle(h);
  const auto f_left = m.face_handle(h), f_right = m.face_handle(m.opposite_halfedge_handle(h));
  m.set_point(kept, target);
  m.collapse(h);
  if (index) {
    for (const auto f : {f_left, f_right})
      if (f.is_valid()) index->remove(f.idx());
    index->move_vertex(kept.idx(), target);
    for (const auto f : m.vf_range(kept)) index->replace(f.idx(), m.triangle(f));
  }
  return kept;
}

}  // namespace refine
