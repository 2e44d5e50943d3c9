#include "refine/mesh/hole_patch.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "refine/mesh/mesh.h"
#include "refine/quality/quality.h"

namespace refine::hole_detail {
namespace {

// Lexicographic: the largest dihedral angle first, then the area (Liepa's weight).
struct Weight {
  double angle = 0, area = 0;
  bool operator<(const Weight& o) const {
    return angle < o.angle || (angle == o.angle && area < o.area);
  }
  Weight operator+(const Weight& o) const { return {std::max(angle, o.angle), area + o.area}; }
};

double angle_between(const Vec3& a, const Vec3& b) {  // unit vectors; zero: the worst
  if (sqrnorm(a) == 0 || sqrnorm(b) == 0) return M_PI;
  return std::acos(std::clamp(dot(a, b), -1.0, 1.0));
}

using Point2 = std::array<double, 2>;

double cross2(const Point2& o, const Point2& a, const Point2& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// A planar polygon's diagonals and winding; false for a polygon in space. Built for the
// corners `at` of the polygon p (a part of it cut off along diagonals: a diagonal of the part
// is one of p), so that a check costs the part's size, not p's.
class Planar {
 public:
  Planar(const Polygon& p, const std::vector<int>& at) {
    if (p.flat.empty()) return;
    for (int i : at) flat_.push_back(p.flat[i]);
    n_ = static_cast<int>(flat_.size());
    double area = 0;
    for (int i = 0, j = n_ - 1; i < n_; j = i++)
      area += flat_[j][0] * flat_[i][1] - flat_[i][0] * flat_[j][1];
    winding_ = area > 0 ? 1 : -1;
  }
  explicit operator bool() const { return n_ > 0; }
  // Corners by their index in `at`.
  bool winds(int i, int j, int k) const {
    return winding_ * cross2(flat_[i], flat_[j], flat_[k]) > 0;
  }
  // Segment i-k crosses no side and its midpoint lies inside.
  bool diagonal(int i, int k) const {
    const Point2 &a = flat_[i], &b = flat_[k];
    for (int s = 0, t = n_ - 1; s < n_; t = s++) {
      if (s == i || s == k || t == i || t == k) continue;
      const Point2 &c = flat_[t], &d = flat_[s];
      if (cross2(a, b, c) * cross2(a, b, d) <= 0 && cross2(c, d, a) * cross2(c, d, b) <= 0)
        return false;
    }
    const Point2 m{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2};
    bool in = false;
    for (int s = 0, t = n_ - 1; s < n_; t = s++) {
      const Point2 &u = flat_[s], &v = flat_[t];
      if ((u[1] > m[1]) != (v[1] > m[1]) &&
          m[0] < (v[0] - u[0]) * (m[1] - u[1]) / (v[1] - u[1]) + u[0])
        in = !in;
    }
    return in;
  }

 private:
  std::vector<Point2> flat_;
  int n_ = 0;
  double winding_ = 1;
};

// Liepa's O(n^3) dynamic programme; triangles by corner index.
void triangulate_small(const Polygon& p, const std::vector<int>& at, std::vector<Triangle>& out) {
  const int n = static_cast<int>(at.size());
  if (n < 3) return;
  auto pos = [&](int i) -> const Vec3& { return p.at[at[i]]; };
  auto side = [&](int i) -> const Vec3& { return p.side_normal[at[i]]; };
  // A side of this sub-polygon that is a side of p has p's normal; the closing chord of a cut
  // loop has none.
  auto real_side = [&](int i) {
    return (at[i] + 1) % static_cast<int>(p.at.size()) == at[(i + 1) % n];
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<Weight> w(n * n);
  std::vector<int> mid(n * n, -1);
  auto chosen_normal = [&](int i, int k) {
    return unit_normal(pos(i), pos(mid[i * n + k]), pos(k));
  };
  const Planar planar(p, at);
  std::vector<signed char> diagonals(planar ? n * n : 0, -1);
  auto diagonal = [&](int i, int k) {
    signed char& d = diagonals[i * n + k];
    if (d < 0) d = planar.diagonal(i, k);
    return d != 0;
  };
  for (int span = 2; span < n; ++span)
    for (int i = 0; i + span < n; ++i) {
      const int k = i + span;
      Weight best{inf, inf};
      for (int j = i + 1; j < k; ++j) {
        // Never one vertex twice in a triangle.
        const int ci = p.corners[at[i]], cj = p.corners[at[j]], ck = p.corners[at[k]];
        if (ci == cj || cj == ck || ci == ck) continue;
        if (planar &&
            (!planar.winds(i, j, k) || (j > i + 1 && !diagonal(i, j)) ||
             (k > j + 1 && !diagonal(j, k)) || (!(i == 0 && k == n - 1) && !diagonal(i, k))))
          continue;
        if (p.joined && ((j > i + 1 && p.joined(ci, cj)) || (k > j + 1 && p.joined(cj, ck)) ||
                         (!(i == 0 && k == n - 1) && p.joined(ci, ck))))
          continue;
        // Both sides of the triangle need a triangulation of their own.
        if (!std::isfinite(w[i * n + j].area) || !std::isfinite(w[j * n + k].area)) continue;
        const Vec3 nt = unit_normal(pos(i), pos(j), pos(k));
        Weight t{sqrnorm(nt) == 0 ? M_PI : 0.0,
                 0.5 * norm(cross(pos(j) - pos(i), pos(k) - pos(i)))};
        auto neighbour = [&](const Vec3& other) {
          t.angle = std::max(t.angle, angle_between(nt, other));
        };
        if (j > i + 1)
          neighbour(chosen_normal(i, j));
        else if (real_side(i) && sqrnorm(side(i)) > 0)
          neighbour(side(i));
        if (k > j + 1)
          neighbour(chosen_normal(j, k));
        else if (real_side(j) && sqrnorm(side(j)) > 0)
          neighbour(side(j));
        if (i == 0 && k == n - 1 && real_side(n - 1) && sqrnorm(side(n - 1)) > 0)
          neighbour(side(n - 1));
        const Weight total = w[i * n + j] + w[j * n + k] + t;
        if (total < best) best = total, mid[i * n + k] = j;
      }
      w[i * n + k] = best;
    }
  std::vector<std::pair<int, int>> todo{{0, n - 1}};
  while (!todo.empty()) {
    const auto [i, k] = todo.back();
    todo.pop_back();
    if (k - i < 2) continue;
    const int j = mid[i * n + k];
    if (j < 0) continue;  // no triangulation without a repeated corner: the patch stays open
    out.push_back({at[i], at[j], at[k]});
    todo.push_back({i, j});
    todo.push_back({j, k});
  }
}

// Large loops (a scan's border cuts a CT surface in thousands of edges) are cut along a short
// chord between corners at least a quarter of the loop apart until the cubic programme is
// cheap: the chords from 64 evenly spaced corners, shortest first, the first one allowed.
// False when no triangulation was found (the patch is then not made).
bool triangulate(const Polygon& p, const std::vector<int>& at, std::vector<Triangle>& out) {
  constexpr int kLargestProgramme = 120, kChordStarts = 64;
  const int n = static_cast<int>(at.size());
  if (n <= kLargestProgramme) {
    const std::size_t before = out.size();
    triangulate_small(p, at, out);
    return static_cast<int>(out.size() - before) == n - 2;
  }
  struct Chord {
    double length2;
    int a, b;
  };
  std::vector<Chord> chords;
  for (int s = 0; s < kChordStarts; ++s) {
    const int a = s * n / kChordStarts;
    for (int b = a + n / 4; b <= a + n - n / 4 && b < n; ++b)
      chords.push_back({sqrnorm(p.at[at[a]] - p.at[at[b]]), a, b});
  }
  std::sort(chords.begin(), chords.end(), [](const Chord& x, const Chord& y) {
    return x.length2 < y.length2 ||
           (x.length2 == y.length2 && (x.a < y.a || (x.a == y.a && x.b < y.b)));
  });
  const Planar planar(p, at);
  for (const Chord& c : chords) {
    // Not two copies of one corner, nor corners an edge of the mesh joins, nor outside.
    if (p.corners[at[c.a]] == p.corners[at[c.b]] ||
        (p.joined && p.joined(p.corners[at[c.a]], p.corners[at[c.b]])) ||
        (planar && !planar.diagonal(c.a, c.b)))
      continue;
    std::vector<int> first(at.begin() + c.a, at.begin() + c.b + 1), second;
    for (int i = c.b; i != c.a; i = (i + 1) % n) second.push_back(at[i]);
    second.push_back(at[c.a]);
    return triangulate(p, first, out) && triangulate(p, second, out);
  }
  return false;
}

// Delaunay flips: the angles facing an edge sum to more than pi.
bool should_flip(const MeshKernel& m, EdgeHandle e) {
  const HalfedgeHandle h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
  const Vec3& a = m.point(m.to_vertex_handle(h0));
  const Vec3& b = m.point(m.to_vertex_handle(h1));
  const Vec3& c = m.point(m.to_vertex_handle(m.next_halfedge_handle(h0)));
  const Vec3& d = m.point(m.to_vertex_handle(m.next_halfedge_handle(h1)));
  auto angle = [](const Vec3& apex, const Vec3& u, const Vec3& v) {
    return angle_between(normalized(u - apex), normalized(v - apex));
  };
  return angle(c, a, b) + angle(d, a, b) > M_PI + 1e-9;
}

// q_area of METHOD.md (quality.h): 4 sqrt(3) area over the sum of the squared edges.
double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
  return q_area(a, b, c);
}

double face_quality(const MeshKernel& m, FaceHandle f) {
  auto v = m.cfv_iter(f);
  const Vec3& a = m.point(*v);
  const Vec3& b = m.point(*++v);
  return quality(a, b, m.point(*++v));
}

// Splitting the edge of h at its midpoint leaves no triangle worse than a fifth, or than 0.7 of
// the worse of the two it splits (a sliver of a long loop's triangulation splits into others
// about as thin, which flips then mend): near a sharp corner, splitting again and again would
// halve a sliver each time.
bool split_keeps_quality(const MeshKernel& m, HalfedgeHandle h) {
  const Vec3& a = m.point(m.from_vertex_handle(h));
  const Vec3& b = m.point(m.to_vertex_handle(h));
  const Vec3 mid = (a + b) * 0.5;
  double before = 1, after = 1;
  for (const HalfedgeHandle g : {h, m.opposite_halfedge_handle(h)}) {
    const Vec3& u = m.point(m.from_vertex_handle(g));
    const Vec3& v = m.point(m.to_vertex_handle(g));
    const Vec3& c = m.point(m.to_vertex_handle(m.next_halfedge_handle(g)));
    before = std::min(before, quality(u, v, c));
    after = std::min({after, quality(u, mid, c), quality(mid, v, c)});
  }
  return after >= std::min(0.2, 0.7 * before);
}

Vec3 face_normal(const MeshKernel& m, FaceHandle f) {
  auto v = m.cfv_iter(f);
  const Vec3& a = m.point(*v);
  const Vec3& b = m.point(*++v);
  const Vec3& c = m.point(*++v);
  return cross(b - a, c - a);
}

}  // namespace

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 n = cross(b - a, c - a);
  const double l = norm(n);
  return l > 0 ? n / l : Vec3{};
}

std::vector<int> fill_polygon(const Polygon& p, double target_mm, Patch& patch) {
  const int fixed = static_cast<int>(p.corners.size());
  std::vector<int> all(fixed);
  for (int i = 0; i < fixed; ++i) all[i] = i;
  std::vector<Triangle> triangles;
  if (!triangulate(p, all, triangles)) return {};  // `patch` gets nothing: it cannot close
  // At most a few new vertices per corner (at least 2000): a hostile loop of 20000 edges 1 mm
  // apart around a large opening would otherwise take tens of millions.
  double area = 0;
  for (const Triangle& t : triangles)
    area += 0.5 * norm(cross(p.at[t[1]] - p.at[t[0]], p.at[t[2]] - p.at[t[0]]));
  const double budget = std::max(4.0 * fixed, 2000.0);
  // (Edges end between 2/3 and 4/3 of the target: half again as many as the area says.)
  if (target_mm > 0)
    target_mm = std::max(target_mm, std::sqrt(1.5 * area / (0.5 * std::sqrt(3.0) * budget)));
  MeshKernel pm;
  for (const Vec3& x : p.at) pm.add_vertex(x);
  bool disc = true;
  for (const Triangle& t : triangles)
    disc =
        disc && pm.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2])).is_valid();
  if (!disc) {  // the triangulation folds onto itself (a loop that doubles back): as it is
    for (Triangle t : triangles) {
      for (int& v : t) v = p.corners[v];
      patch.triangles.push_back(t);
    }
    return {};
  }
  if (!(target_mm > 0)) {
    for (Triangle t : triangles) {
      for (int& v : t) v = p.corners[v];
      patch.triangles.push_back(t);
    }
    return {};
  }
  // Each new vertex to the mean of its neighbours, in turn, unless that turns one of its
  // triangles over (the mean of a ring around a reflex corner can lie outside it) or makes the
  // worst of them worse (new vertices of a sharp corner's fan would bunch up on one point).
  auto relax = [&](int iterations) {
    for (int it = 0; it < iterations; ++it)
      for (const VertexHandle v : pm.vertices()) {
        if (v.idx() < fixed) continue;
        Vec3 sum;
        int count = 0;
        for (const VertexHandle w : pm.vv_range(v)) sum += pm.point(w), ++count;
        if (!count) continue;
        const Vec3 was = pm.point(v);
        std::vector<Vec3> before;
        double worst_before = 1;
        for (const FaceHandle f : pm.vf_range(v)) {
          before.push_back(face_normal(pm, f));
          worst_before = std::min(worst_before, face_quality(pm, f));
        }
        pm.point(v) = sum / static_cast<double>(count);
        std::size_t i = 0;
        bool keep = true;
        for (const FaceHandle f : pm.vf_range(v))
          keep = keep && dot(face_normal(pm, f), before[i++]) > 0 &&
                 face_quality(pm, f) >= worst_before;
        if (!keep) pm.point(v) = was;
      }
  };
  // A flip must not join two corners that are one vertex or joined in the mesh already.
  auto may_join = [&](EdgeHandle e) {
    const int c = pm.to_vertex_handle(pm.next_halfedge_handle(pm.halfedge_handle(e, 0))).idx();
    const int d = pm.to_vertex_handle(pm.next_halfedge_handle(pm.halfedge_handle(e, 1))).idx();
    if (c >= fixed || d >= fixed) return true;
    const int a = p.corners[c], b = p.corners[d];
    return a != b && !(p.joined && p.joined(a, b));
  };
  for (int pass = 0; pass < 12; ++pass) {
    bool split = false;
    const std::size_t edges = pm.n_edges();
    for (std::size_t i = 0; i < edges; ++i) {
      const EdgeHandle e(static_cast<int>(i));
      if (pm.is_boundary(e)) continue;
      const HalfedgeHandle h = pm.halfedge_handle(e, 0);
      const Vec3 &a = pm.point(pm.from_vertex_handle(h)), &b = pm.point(pm.to_vertex_handle(h));
      if (norm(b - a) <= 4.0 / 3.0 * target_mm || !split_keeps_quality(pm, h)) continue;
      pm.split(e, (a + b) * 0.5);
      split = true;
    }
    for (int round = 0; round < 3; ++round)
      for (const EdgeHandle e : pm.edges())
        if (!pm.is_boundary(e) && pm.is_flip_ok(e) && should_flip(pm, e) && may_join(e)) pm.flip(e);
    relax(5);
    if (!split) break;
  }
  relax(30);
  std::vector<int> id(pm.n_vertices()), made;
  for (const VertexHandle v : pm.vertices()) {
    if (v.idx() < fixed) {
      id[v.idx()] = p.corners[v.idx()];
    } else {
      id[v.idx()] = patch.add(pm.point(v));
      made.push_back(id[v.idx()]);
    }
  }
  for (const FaceHandle f : pm.faces()) {
    Triangle t;
    int c = 0;
    for (const VertexHandle v : pm.fv_range(f)) t[c++] = id[v.idx()];
    patch.triangles.push_back(t);
  }
  return made;
}

}  // namespace refine::hole_detail
