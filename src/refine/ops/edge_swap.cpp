#include "refine/ops/edge_swap.h"

#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/mesh/surface_grid.h"
#include "refine/mesh/triangle_index.h"
#include "refine/quality/quality.h"

namespace refine {
namespace {

Vec3 face_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  return normalized(cross(b - a, c - a));
}

// Valences and ideal valences held per vertex and updated by each flip: OpenMesh's
// valence() walks the one-ring, and the sweep asks for eight of them per edge.
struct ValenceCache {
  std::vector<int> valence, ideal;
  explicit ValenceCache(const Mesh& m) {
    for (auto v : m.vertices()) {
      valence.push_back(static_cast<int>(m.valence(v)));
      ideal.push_back(m.is_boundary(v) ? 4 : 6);
    }
  }
  long long term(VertexHandle v, int delta) const {
    const long long d = valence[v.idx()] + delta - ideal[v.idx()];
    return d * d;
  }
  long long total() const {
    long long r = 0;
    for (std::size_t v = 0; v < valence.size(); ++v) {
      const long long d = valence[v] - ideal[v];
      r += d * d;
    }
    return r;
  }
};

// OpenMesh's is_flip_ok(), walking the smaller of the two one-rings for the edge the flip
// would make (it walks c's, at a fan pole a walk around the pole for each of its edges).
bool flip_is_ok(const Mesh& m, EdgeHandle e, const ValenceCache& vc) {
  if (m.is_boundary(e)) return false;
  VertexHandle c = m.to_vertex_handle(m.next_halfedge_handle(m.halfedge_handle(e, 0)));
  VertexHandle d = m.to_vertex_handle(m.next_halfedge_handle(m.halfedge_handle(e, 1)));
  if (c == d) return false;
  if (vc.valence[c.idx()] > vc.valence[d.idx()]) std::swap(c, d);
  for (const VertexHandle w : m.vv_range(c))
    if (w == d) return false;
  return true;
}

struct Quad {
  VertexHandle a, b, c, d;  // edge a-b; c opposite in a's face, d in b's face
};

Quad quad_of(const Mesh& m, EdgeHandle e) {
  const auto h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
  return {m.from_vertex_handle(h0), m.to_vertex_handle(h0),
          m.to_vertex_handle(m.next_halfedge_handle(h0)),
          m.to_vertex_handle(m.next_halfedge_handle(h1))};
}

// Geometric legality: the two new triangles keep a positive area and neither turns by more
// than the allowed angle from the two old triangles (no fold-over across a crease).
bool swap_keeps_geometry(const Mesh& m, const Quad& q, double min_cos) {
  const Vec3 &a = m.point(q.a), &b = m.point(q.b), &c = m.point(q.c), &d = m.point(q.d);
  // Old faces (a, b, c) and (b, a, d); new faces (c, d, b)... oriented as OpenMesh flips:
  const Vec3 n_old1 = face_normal(a, b, c), n_old2 = face_normal(b, a, d);
  const Vec3 n_new1 = face_normal(c, a, d), n_new2 = face_normal(d, b, c);
  const double area1 = norm(cross(a - c, d - c)), area2 = norm(cross(b - d, c - d));
  const double scale = sqrnorm(c - d) + sqrnorm(a - b);
  if (!(area1 > 1e-10 * scale && area2 > 1e-10 * scale)) return false;
  for (const Vec3& nn : {n_new1, n_new2})
    for (const Vec3& no : {n_old1, n_old2})
      if (dot(nn, no) < min_cos) return false;
  return true;
}

// The smallest angle of the quad's two triangles after the swap.
double angle_after_swap(const Mesh& m, const Quad& q) {
  const Vec3 &a = m.point(q.a), &b = m.point(q.b), &c = m.point(q.c), &d = m.point(q.d);
  return std::min(smallest_angle_deg(c, a, d), smallest_angle_deg(d, b, c));
}

double smallest_angle_deg(const Mesh& m, FaceHandle f) {
  const Triangle t = m.triangle(f);
  return smallest_angle_deg(m.point(VertexHandle(t[0])), m.point(VertexHandle(t[1])),
                            m.point(VertexHandle(t[2])));
}

}  // namespace

long long total_relaxation_index(const Mesh& mesh) {
  return ValenceCache(mesh).total();
}

EdgeSwapStats swap_edges(Mesh& m, const EdgeSwapParams& params) {
  EdgeSwapStats stats;
  ValenceCache vc(m);
  // Faces keep their handles through flips, so the index can follow them by number.
  std::unique_ptr<TriangleIndex> index;
  if (params.prevent_crossings)
    index = std::make_unique<TriangleIndex>(m.positions(), m.triangles());
  stats.relaxation_before = vc.total();
  const double min_cos = std::cos(params.max_normal_change_deg * M_PI / 180.0);
  // Each face's smallest angle, kept through the flips: the angle rule reads the pair's
  // for every edge of every pass, and most edges are then passed over without computing the
  // swapped pair's (on the 512^3 remesh row the angles took most of ES's time).
  std::vector<double> face_angle;
  if (params.min_angle_deg > 0) {
    face_angle.resize(m.n_faces());
    for (const FaceHandle f : m.faces()) face_angle[f.idx()] = smallest_angle_deg(m, f);
  }
  // The faces a swap made in this pass (the pass number). A hub's edge (kHubValence) whose
  // faces a swap made in the same pass waits for the next: a fan pole is thinned every other
  // edge a pass, in rounds, where swapping its edges in turn merged them into one triangle,
  // wider at each swap, that the crossing index took in anew each time (N^2 / 2 cells).
  std::vector<int> made_in_pass(m.n_faces(), -1);
  for (int pass = 0; pass < params.max_passes; ++pass) {
    int swapped = 0;
    for (auto e : m.edges()) {
      if (m.is_boundary(e)) continue;
      const Quad q = quad_of(m, e);
      // a and b lose an edge: valence 3 would become 2 (a degenerate fan).
      if (vc.valence[q.a.idx()] <= 3 || vc.valence[q.b.idx()] <= 3) continue;
      if ((vc.valence[q.a.idx()] >= kHubValence || vc.valence[q.b.idx()] >= kHubValence) &&
          (made_in_pass[m.face_handle(m.halfedge_handle(e, 0)).idx()] == pass ||
           made_in_pass[m.face_handle(m.halfedge_handle(e, 1)).idx()] == pass))
        continue;
      const long long before =
          vc.term(q.a, 0) + vc.term(q.b, 0) + vc.term(q.c, 0) + vc.term(q.d, 0);
      const long long after =
          vc.term(q.a, -1) + vc.term(q.b, -1) + vc.term(q.c, 1) + vc.term(q.d, 1);
      const auto f0 = m.face_handle(m.halfedge_handle(e, 0)),
                 f1 = m.face_handle(m.halfedge_handle(e, 1));
      bool for_angle = false;
      if (params.min_angle_deg > 0) {
        const double angle_before = std::min(face_angle[f0.idx()], face_angle[f1.idx()]);
        // Neither rule can take a pair at or over the target whose valences would not gain.
        if (angle_before >= params.min_angle_deg && after >= before) continue;
        const double angle_after = angle_after_swap(m, q);
        for_angle = angle_before < params.min_angle_deg && angle_after > angle_before + 1e-9;
        if (!for_angle &&
            (after >= before || angle_after < std::min(params.min_angle_deg, angle_before)))
          continue;
      } else if (after >= before) {
        continue;
      }
      // Topological legality (no duplicate edge c-d), then geometry.
      if (!flip_is_ok(m, e, vc) || !swap_keeps_geometry(m, q, min_cos)) continue;
      if (index) {
        const Triangle t0{q.c.idx(), q.a.idx(), q.d.idx()}, t1{q.d.idx(), q.b.idx(), q.c.idx()};
        const std::vector<int> skip{f0.idx(), f1.idx()};
        if (index->crosses_any(t0, skip) || index->crosses_any(t1, skip)) {
          ++stats.refused_crossing;
          continue;
        }
      }
      m.flip(e);
      for (auto f :
           {m.face_handle(m.halfedge_handle(e, 0)), m.face_handle(m.halfedge_handle(e, 1))}) {
        made_in_pass[f.idx()] = pass;
        if (index) index->replace(f.idx(), m.triangle(f));
        if (!face_angle.empty()) face_angle[f.idx()] = smallest_angle_deg(m, f);
      }
      --vc.valence[q.a.idx()], --vc.valence[q.b.idx()];
      ++vc.valence[q.c.idx()], ++vc.valence[q.d.idx()];
      ++swapped;
      stats.for_angle += for_angle && after >= before;
    }
    stats.swaps += swapped;
    stats.passes = pass + 1;
    if (swapped == 0) break;
  }
  stats.relaxation_after = vc.total();
  return stats;
}

}  // namespace refine
