#include "refine/ops/handle_cut.h"

#include <algorithm>
#include <cmath>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/triangle_index.h"
#include "refine/ops/edge_collapse.h"
#include "refine/quality/quality.h"

namespace refine {
namespace {

using VH = VertexHandle;
using HH = HalfedgeHandle;
using FH = FaceHandle;
using Loop = std::array<int, 3>;

// How far each copy of a loop vertex moves towards its side's neighbours: far enough apart
// that the two sides do not touch, near enough that the tube keeps its shape.
constexpr double kSideShift = 0.2;

double perimeter(const Mesh& m, const Loop& l) {
  return norm(m.position(l[1]) - m.position(l[0])) + norm(m.position(l[2]) - m.position(l[1])) +
         norm(m.position(l[0]) - m.position(l[2]));
}

// The faces around from(out), turning from `out` towards the halfedge that ends at `stop`
// (that one's face excluded): the faces on the left of the path ... -> from(out) -> to(out).
bool fan_until(const Mesh& m, HH out, VH stop, std::vector<FH>& faces) {
  HH h = out;
  do {
    if (m.is_boundary(h)) return false;
    faces.push_back(m.face_handle(h));
    h = m.ccw_rotated_halfedge_handle(h);
    if (m.to_vertex_handle(h) == stop) return true;
  } while (h != out);
  return false;
}

struct Side {
  std::vector<FH> faces;         // around the loop's vertices, each once, in fan order
  std::array<Vec3, 3> shift;     // how far each loop vertex's copy on this side moves
  std::array<Vec3, 3> moved_to;  // and where it goes
};

// One side of the loop a -> b -> c -> a: with `left`, the faces on its left.
bool collect_side(const Mesh& m, const std::array<VH, 3>& v, bool left, double max_shift,
                  Side& side) {
  for (int k = 0; k < 3; ++k) {
    const VH at = v[k], next = v[(k + 1) % 3], prev = v[(k + 2) % 3];
    const HH out = m.find_halfedge(at, left ? next : prev);
    std::vector<FH> fan;
    if (!out.is_valid() || !fan_until(m, out, left ? prev : next, fan)) return false;
    Vec3 sum{0, 0, 0};
    int n = 0;
    for (const FH f : fan)
      for (const VH w : m.fv_range(f))
        if (w != v[0] && w != v[1] && w != v[2]) {
          sum += m.point(w);
          ++n;
        }
    if (n == 0) return false;
    Vec3 shift = (sum * (1.0 / n) - m.point(at)) * kSideShift;
    // Never farther than the loop's mean edge: on a tube that is thin for the target edge, a
    // short way off the surface.
    if (norm(shift) > max_shift) shift = shift * (max_shift / norm(shift));
    side.shift[k] = shift;
    side.moved_to[k] = m.point(at) + shift;
    // In fan order, each once (the order OpenMesh gets them back in).
    for (const FH f : fan)
      if (std::find(side.faces.begin(), side.faces.end(), f) == side.faces.end())
        side.faces.push_back(f);
  }
  return true;
}

bool is_loop_of_edges(const Mesh& m, const std::array<VH, 3>& v) {
  for (int k = 0; k < 3; ++k) {
    const HH h = m.find_halfedge(v[k], v[(k + 1) % 3]);
    if (!h.is_valid() || m.is_boundary(m.edge_handle(h))) return false;
  }
  const HH h = m.find_halfedge(v[0], v[1]);
  for (const HH side : {h, m.opposite_halfedge_handle(h)})
    if (m.to_vertex_handle(m.next_halfedge_handle(side)) == v[2]) return false;  // a triangle
  return true;
}

Triangle renamed(const Mesh& m, FH f, const std::array<VH, 3>& from, int first_copy) {
  Triangle t = m.triangle(f);
  for (int& c : t)
    for (int k = 0; k < 3; ++k)
      if (c == from[k].idx()) c = first_copy + k;
  return t;
}

// Do the loop's two sides join through the rest of the surface (a handle)? Grows both sides
// across every edge but the loop's, a face from each in turn, until they meet or one runs out
// (the loop parts the surface: a neck, or the ring of a vertex of valence 3): the cost of the
// smaller side, or of the path between the two.
bool is_handle(const Mesh& m, const Side& left, const Side& right,
               const std::array<EdgeHandle, 3>& loop, std::vector<char>& side_of) {
  std::vector<FH> grown[2] = {left.faces, right.faces};
  for (int s = 0; s < 2; ++s)
    for (const FH f : grown[s]) side_of[f.idx()] = static_cast<char>(s + 1);
  std::size_t next[2] = {0, 0};
  bool joined = false, parted = false;
  while (!joined && !parted) {
    for (int s = 0; s < 2 && !joined && !parted; ++s) {
      if (next[s] == grown[s].size()) {
        parted = true;
        break;
      }
      const FH f = grown[s][next[s]++];
      for (const HH h : m.fh_range(f)) {
        const EdgeHandle e = m.edge_handle(h);
        if (e == loop[0] || e == loop[1] || e == loop[2] || m.is_boundary(e)) continue;
        const FH g = m.face_handle(m.opposite_halfedge_handle(h));
        if (side_of[g.idx()] == 0) {
          side_of[g.idx()] = static_cast<char>(s + 1);
          grown[s].push_back(g);
        } else if (side_of[g.idx()] != s + 1) {
          joined = true;
          break;
        }
      }
    }
  }
  for (const auto& faces : grown)
    for (const FH f : faces) side_of[f.idx()] = 0;
  return joined;
}

enum class CutResult { Cut, NotAHandle, RefusedShape, RefusedCrossing };

struct CutPlan {
  Side left, right;
};

// Whether the loop is a handle the cut may take, and its two sides. Loops at a hub (its fan
// would be walked and checked whole) or on a scan cap (ED leaves cap vertices in their plane)
// are left, as RM leaves them.
CutResult plan_cut(const Mesh& m, const std::array<VH, 3>& v, std::vector<char>& side_of,
                   CutPlan& plan) {
  for (const VH c : v)
    if (is_hub(m, c) || m.on_scan_cap(c)) return CutResult::RefusedShape;
  const double mean_edge = perimeter(m, {v[0].idx(), v[1].idx(), v[2].idx()}) / 3;
  if (!collect_side(m, v, true, mean_edge, plan.left) ||
      !collect_side(m, v, false, mean_edge, plan.right))
    return CutResult::RefusedShape;
  std::array<EdgeHandle, 3> loop;
  for (int k = 0; k < 3; ++k) loop[k] = m.edge_handle(m.find_halfedge(v[k], v[(k + 1) % 3]));
  if (!is_handle(m, plan.left, plan.right, loop, side_of)) return CutResult::NotAHandle;
  // Each copy must go to its own side of the loop's plane, or moving the sides apart folds one.
  const Vec3 n = cross(m.point(v[1]) - m.point(v[0]), m.point(v[2]) - m.point(v[0]));
  const double left_sign = dot(plan.left.shift[0], n) > 0 ? 1 : -1;
  for (int k = 0; k < 3; ++k)
    if (!(left_sign * dot(plan.left.shift[k], n) > 0 &&
          left_sign * dot(plan.right.shift[k], n) < 0))
      return CutResult::RefusedShape;
  std::vector<FH> both = plan.left.faces;
  both.insert(both.end(), plan.right.faces.begin(), plan.right.faces.end());
  std::sort(both.begin(), both.end());
  if (std::adjacent_find(both.begin(), both.end()) != both.end()) return CutResult::RefusedShape;
  return CutResult::Cut;
}

// The cut's triangles: the left side's faces with the copies (numbered from the first free
// vertex number, as OpenMesh adds vertices at the end), then the two closing triangles.
struct CutTriangles {
  int first_copy = 0;
  std::vector<Triangle> left;  // left.faces renamed, then the left and the right caps
};

CutTriangles cut_triangles(const Mesh& m, const std::array<VH, 3>& v, const CutPlan& plan) {
  CutTriangles t;
  t.first_copy = static_cast<int>(m.n_vertices());
  for (const FH f : plan.left.faces) t.left.push_back(renamed(m, f, v, t.first_copy));
  t.left.push_back({t.first_copy + 1, t.first_copy, t.first_copy + 2});
  t.left.push_back({v[0].idx(), v[1].idx(), v[2].idx()});
  return t;
}

// Would the cut's triangles cross the mesh? With `keep` (the cut is made), the index keeps
// the loop's new positions and the copies'; else it is left as it was.
bool cut_crosses(const Mesh& m, const std::array<VH, 3>& v, const CutPlan& plan,
                 const CutTriangles& t, TriangleIndex& index, bool keep) {
  std::vector<Triangle> after = t.left;
  std::vector<int> skip;
  for (const FH f : plan.right.faces) {
    after.push_back(m.triangle(f));
    skip.push_back(f.idx());
  }
  for (const FH f : plan.left.faces) skip.push_back(f.idx());
  for (int k = 0; k < 3; ++k) {
    index.move_vertex(v[k].idx(), plan.right.moved_to[k]);
    index.move_vertex(t.first_copy + k, plan.left.moved_to[k]);
  }
  const bool crosses = index.crosses_any(after, skip);
  if (crosses || !keep)
    for (int k = 0; k < 3; ++k) index.move_vertex(v[k].idx(), m.point(v[k]));
  return crosses;
}

CutResult cut_loop(Mesh& m, const std::array<VH, 3>& v, TriangleIndex* index,
                   std::vector<char>& side_of, std::vector<std::pair<int, int>>& copies) {
  CutPlan plan;
  if (const CutResult why = plan_cut(m, v, side_of, plan); why != CutResult::Cut) return why;
  const Side& left = plan.left;
  const Side& right = plan.right;
  CutTriangles cut = cut_triangles(m, v, plan);
  if (index && cut_crosses(m, v, plan, cut, *index, true)) return CutResult::RefusedCrossing;
  std::vector<Triangle>& left_triangles = cut.left;

  for (const FH f : left.faces) m.delete_face(f, false);
  std::array<VH, 3> copy;
  for (int k = 0; k < 3; ++k) {
    copy[k] = m.add_vertex(left.moved_to[k]);
    copies.emplace_back(copy[k].idx(), v[k].idx());
    m.reset_vertex_state(copy[k]);
    m.set_on_scan_cap(copy[k], false);
    m.travel_mm(copy[k]) = norm(left.shift[k]);  // off the surface: counts against the budget
    m.set_position(v[k].idx(), right.moved_to[k]);
    m.reset_vertex_state(v[k]);
    m.travel_mm(v[k]) = norm(right.shift[k]);
  }
  std::vector<std::pair<FH, Triangle>> added;
  for (const Triangle& t : left_triangles) {
    const FH f = m.add_face(VH(t[0]), VH(t[1]), VH(t[2]));
    // The faces go back as they were but for the copies; each edge keeps both its faces on one
    // side, so every vertex's ring closes again and OpenMesh has no reason to refuse.
    if (!f.is_valid()) throw NumericalError("internal check failed: a handle cut left a hole");
    added.emplace_back(f, t);
  }
  m.add_handles_cut(1);
  if (index) {
    for (const FH f : left.faces) index->remove(f.idx());
    for (const FH f : right.faces) index->replace(f.idx(), m.triangle(f));
    for (const auto& [f, t] : added) index->replace(f.idx(), t);
  }
  return CutResult::Cut;
}

}  // namespace

std::vector<char> corners_of_triangles_under(const Mesh& m, double deg) {
  std::vector<char> at(m.n_vertices(), 0);
  for (const FH f : m.faces()) {
    const Triangle t = m.triangle(f);
    if (smallest_angle_deg(m.position(t[0]), m.position(t[1]), m.position(t[2])) < deg)
      for (const int c : t) at[c] = 1;
  }
  return at;
}

std::vector<char> vertices_near_boundary(const Mesh& m, int rings) {
  std::vector<char> at(m.n_vertices(), 0);
  std::vector<VH> frontier;
  for (const VH v : m.vertices())
    if (m.is_boundary(v)) {
      at[v.idx()] = 1;
      frontier.push_back(v);
    }
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<VH> next;
    for (const VH v : frontier)
      for (const VH w : m.vv_range(v))
        if (!at[w.idx()]) {
          at[w.idx()] = 1;
          next.push_back(w);
        }
    frontier = std::move(next);
  }
  return at;
}

std::vector<Loop> thin_handle_loops(const Mesh& m, double max_perimeter_mm,
                                    const std::vector<char>* at) {
  std::vector<Loop> loops;
  if (!(max_perimeter_mm > 0)) return loops;
  auto wanted = [at](int v) { return !at || (*at)[v]; };
  std::vector<int> mark(m.n_vertices(), -1);
  // Hubs are skipped: walking a hub's ring for each neighbour would cost its valence squared.
  for (const VH a : m.vertices()) {
    if (m.status(a).deleted() || is_hub(m, a)) continue;
    for (const VH w : m.vv_range(a)) mark[w.idx()] = a.idx();
    // Each loop once: from its smallest vertex a, through b < c.
    for (const HH ab : m.voh_range(a)) {
      const VH b = m.to_vertex_handle(ab);
      if (b.idx() < a.idx() || m.is_boundary(m.edge_handle(ab)) || is_hub(m, b)) continue;
      const VH left = m.to_vertex_handle(m.next_halfedge_handle(ab));
      const VH right = m.to_vertex_handle(m.next_halfedge_handle(m.opposite_halfedge_handle(ab)));
      for (const HH bc : m.voh_range(b)) {
        const VH c = m.to_vertex_handle(bc);
        if (c.idx() < b.idx() || mark[c.idx()] != a.idx() || c == left || c == right) continue;
        if (!wanted(a.idx()) && !wanted(b.idx()) && !wanted(c.idx())) continue;
        const Loop l{a.idx(), b.idx(), c.idx()};
        if (is_loop_of_edges(m, {a, b, c}) && perimeter(m, l) < max_perimeter_mm)
          loops.push_back(l);
      }
    }
  }
  std::stable_sort(loops.begin(), loops.end(),
                   [&](const Loop& x, const Loop& y) { return perimeter(m, x) < perimeter(m, y); });
  return loops;
}

bool has_thin_handle_to_cut(const Mesh& m, double max_perimeter_mm, const std::vector<char>* at) {
  const std::vector<Loop> loops = thin_handle_loops(m, max_perimeter_mm, at);
  if (loops.empty()) return false;
  std::vector<char> side_of(m.n_faces(), 0);
  TriangleIndex index(m.positions(), m.triangles());
  for (const Loop& l : loops) {
    const std::array<VH, 3> v{VH(l[0]), VH(l[1]), VH(l[2])};
    CutPlan plan;
    if (plan_cut(m, v, side_of, plan) == CutResult::Cut &&
        !cut_crosses(m, v, plan, cut_triangles(m, v, plan), index, false))
      return true;
  }
  return false;
}

HandleCutStats cut_thin_handles(Mesh& m, double max_perimeter_mm, TriangleIndex* index,
                                const std::vector<char>* at) {
  HandleCutStats s;
  std::vector<char> side_of;
  for (const Loop& l : thin_handle_loops(m, max_perimeter_mm, at)) {
    side_of.resize(m.n_faces(), 0);
    const std::array<VH, 3> v{VH(l[0]), VH(l[1]), VH(l[2])};
    // An earlier cut may have taken one of its edges or moved its corners.
    if (!is_loop_of_edges(m, v) || !(perimeter(m, l) < max_perimeter_mm)) continue;
    switch (cut_loop(m, v, index, side_of, s.copies)) {
      case CutResult::Cut:
        ++s.cut;
        break;
      case CutResult::NotAHandle:
        ++s.not_handles;
        break;
      case CutResult::RefusedShape:
        ++s.refused_shape;
        break;
      case CutResult::RefusedCrossing:
        ++s.refused_crossing;
        break;
    }
  }
  return s;
}

}  // namespace refine
