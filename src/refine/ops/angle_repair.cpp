#include "refine/ops/angle_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "refine/core/closest_point.h"
#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/triangle_index.h"
#include "refine/ops/edge_collapse.h"
#include "refine/ops/edge_detector.h"
#include "refine/quality/quality.h"

namespace refine {
namespace {

using VH = VertexHandle;
using HH = HalfedgeHandle;

// A needle's collapse may lengthen the longest edge around it by this factor (or reach RM's
// split threshold), and turn a surviving triangle by this much (degrees). RM's own guards
// (4/3 of the target, 30 degrees) refused most needles ED leaves in sulci, where the ring is
// stretched and bent (ch2 from a threshold: 842 of 1300 tries); RM splits what grew too long.
constexpr double kEdgeGrowth = 1.25;
constexpr double kMaxTurnDeg = 45;
// A tangential move the detector finds no edge for may still leave the vertex this far from
// the surface its ring spans (voxel lengths).
constexpr double kOffTheEdgeVoxels = 0.1;
// A boundary vertex slides at most this many target edges along the boundary: its bend's cut
// then takes less of the surface than a collapse along the boundary may (an edge under 4/5 of
// the target).
constexpr double kMaxSlideEdges = 0.4;

// The corners of f with vertex `moved` at `at` (any other vertex where it is).
std::array<Vec3, 3> corners(const Mesh& m, FaceHandle f, VH moved = VH(), const Vec3& at = {}) {
  std::array<Vec3, 3> c;
  int k = 0;
  for (const VH v : m.fv_range(f)) c[k++] = v == moved ? at : m.point(v);
  return c;
}

double min_angle(const std::array<Vec3, 3>& c) {
  return smallest_angle_deg(c[0], c[1], c[2]);
}

Vec3 face_normal(const std::array<Vec3, 3>& c) {
  return cross(c[1] - c[0], c[2] - c[0]);
}

// A smallest-angle target with what a cheap superset test of "under it" needs (no atan2):
// the squared cosine of an angle 0.1 degree larger. The repair asks it of every triangle
// several times a round, and after most EDs only a handful are under the target.
struct AngleTarget {
  explicit AngleTarget(double degrees)
      : deg(degrees), cos2(std::pow(std::cos((degrees + 0.1) * M_PI / 180.0), 2)) {}
  double deg, cos2;
};

// Some corner's cosine over the margin's: the exact angle decides among the triangles it passes.
bool may_be_below(const std::array<Vec3, 3>& c, const AngleTarget& target) {
  const double cos2 = target.cos2;
  for (int i = 0; i < 3; ++i) {
    const Vec3 u = c[(i + 1) % 3] - c[i], w = c[(i + 2) % 3] - c[i];
    const double d = dot(u, w), uu = sqrnorm(u), ww = sqrnorm(w);
    // Degenerate (or so short that the products underflow): the exact test decides.
    if (!(uu * ww > 1e-300)) return true;
    if (d > 0 && d * d > cos2 * uu * ww) return true;
  }
  return false;
}

double min_angle_if_below(const std::array<Vec3, 3>& c, const AngleTarget& target) {
  return may_be_below(c, target) ? min_angle(c) : 180.0;
}

bool below(const Mesh& m, FaceHandle f, const AngleTarget& target) {
  return min_angle_if_below(corners(m, f), target) < target.deg;
}

int count_below(const Mesh& m, double target_deg) {
  const AngleTarget target(target_deg);
  int n = 0;
  for (const FaceHandle f : m.faces()) n += below(m, f, target);
  return n;
}

// Why the last move of a vertex was refused, in the order in which a triangle's reasons are
// reported (the largest of its corners').
enum class Refusal { None, NoGain, OffTheEdge, Capture, Crossing, Pinned };

class AngleRepair {
 public:
  AngleRepair(Mesh& m, const ScaleSpaceEdgeDetector& d, const std::vector<Vec3>& ed_start,
              const AngleRepairParams& p)
      : m_(m), detector_(d), start_(ed_start), p_(p), bright_(d.bright_sides(m)) {
    if (p.prevent_crossings) index_ = std::make_unique<TriangleIndex>(m.positions(), m.triangles());
  }

  int unfolds() const { return unfolds_; }
  const std::vector<Vec3>& starts() const { return start_; }

  // Counts each triangle left under the target by its corners' strongest refusal.
  void count_what_blocks(AngleRepairStats& stats) {
    refusal_.resize(m_.n_vertices(), Refusal::None);
    for (const FaceHandle f : faces_below()) {
      Refusal why = Refusal::None;
      for (const VH v : m_.fv_range(f))
        why = std::max(why, may_move(v) || may_slide(v) ? refusal_[v.idx()] : Refusal::Pinned);
      // By Refusal, in its order (a corner never tried counts as no better place).
      static constexpr int AngleRepairStats::*kLeft[] = {
          &AngleRepairStats::left_no_gain,  &AngleRepairStats::left_no_gain,
          &AngleRepairStats::left_off_edge, &AngleRepairStats::left_capture,
          &AngleRepairStats::left_crossing, &AngleRepairStats::left_pinned};
      ++(stats.*kLeft[static_cast<int>(why)]);
    }
  }

  void run(AngleRepairStats& stats) {
    for (int round = 0; round < p_.rounds; ++round) {
      const int splits = split_long_edges();
      const int collapses = collapse_needles(), moves = move_vertices();
      stats.splits += splits;
      stats.collapses += collapses;
      stats.moves += moves;
      if (splits + collapses + moves == 0) break;
    }
  }

 private:
  // A thin wall's fit (also one clamped at D, whose status is CaptureLimit) keeps its
  // thickness: the detector's search alone would not find that place again.
  bool may_move(VH v) const {
    return !m_.is_boundary(v) && !m_.on_scan_cap(v) && !on_fitted_wall(v);
  }

  // Where the ED put v on an edge (and the crossing guard let it go there).
  bool on_edge(VH v) const { return on_an_edge(m_.edge_status(v)) && !m_.held_back(v); }

  bool within_capture(VH v, const Vec3& at) const {
    return norm(at - start_[v.idx()]) <= detector_.params().max_distance_mm;
  }

  // A point `step` from where the ED put v, located again at the scale of that step, as ED
  // does a vertex that moved that far (tracked, where that is the final scale). Vertices not on
  // an edge are not looked for (they were not found there either).
  std::optional<Vec3> relocate(VH v, const Vec3& at, double step) const {
    if (!on_edge(v)) return at;
    const double capture = detector_.params().max_distance_mm;
    const double fine = detector_.final_sigma_mm();
    const double start = std::min(std::max(2 * step, fine), capture);
    const EdgeLocation e =
        detector_.locate(at, capture, bright_[v.idx()], nullptr, start, start < capture);
    if (!on_an_edge(e.status) || norm(e.position - at) > std::max(step, fine)) return std::nullopt;
    return e.position;
  }

  // The triangles under the target, worst first.
  std::vector<FaceHandle> faces_below() const {
    std::vector<std::pair<double, FaceHandle>> bad;
    for (const FaceHandle f : m_.faces()) {
      const double a = min_angle_if_below(corners(m_, f), target_);
      if (a < p_.min_angle_deg) bad.emplace_back(a, f);
    }
    std::sort(bad.begin(), bad.end(), [](const auto& x, const auto& y) {
      return x.first < y.first || (x.first == y.first && x.second.idx() < y.second.idx());
    });
    std::vector<FaceHandle> faces;
    for (const auto& b : bad) faces.push_back(b.second);
    return faces;
  }

  // f's longest (or shortest) edge and its length.
  std::pair<HH, double> extreme_edge(FaceHandle f, bool longest) const {
    HH best;
    double length = 0;
    for (const HH h : m_.fh_range(f)) {
      const double l = norm(m_.point(m_.to_vertex_handle(h)) - m_.point(m_.from_vertex_handle(h)));
      if (!best.is_valid() || (longest ? l > length : l < length)) best = h, length = l;
    }
    return {best, length};
  }

  // The longest edge of a triangle under the target, when RM would split it too (over 4/3 of
  // the target edge): split at its midpoint, where the detector finds the edge from there.
  int split_long_edges() {
    int splits = 0;
    for (const FaceHandle f : faces_below()) {
      if (m_.status(f).deleted() || !below(m_, f, target_)) continue;
      const auto [longest, length] = extreme_edge(f, true);
      if (length > 4.0 / 3.0 * p_.target_edge_mm) splits += try_split(m_.edge_handle(longest));
    }
    return splits;
  }

  bool try_split(EdgeHandle e) {
    if (m_.is_boundary(e)) return false;
    const HH h = m_.halfedge_handle(e, 0), o = m_.opposite_halfedge_handle(h);
    const VH a = m_.from_vertex_handle(h), b = m_.to_vertex_handle(h);
    if (!may_move(a) || !may_move(b) || is_hub(m_, a) || is_hub(m_, b)) return false;
    const VH c = m_.to_vertex_handle(m_.next_halfedge_handle(h));
    const VH d = m_.to_vertex_handle(m_.next_halfedge_handle(o));
    const Vec3 mid = (m_.point(a) + m_.point(b)) * 0.5;
    const Vec3 bright = bright_[a.idx()] + bright_[b.idx()];
    const double capture = detector_.params().max_distance_mm;
    const EdgeLocation found =
        detector_.locate(mid, capture, norm(bright) > 0 ? normalized(bright) : Vec3{}, nullptr);
    if (!on_an_edge(found.status)) return false;
    const Vec3 at = found.position;
    // Old triangles (a, b, c) and (b, a, d); new (a, at, c), (at, b, c), (b, at, d), (at, a, d).
    const Vec3 &pa = m_.point(a), &pb = m_.point(b), &pc = m_.point(c), &pd = m_.point(d);
    const std::array<std::array<Vec3, 3>, 4> after{
        {{pa, at, pc}, {at, pb, pc}, {pb, at, pd}, {at, pa, pd}}};
    const Vec3 n_left = normalized(face_normal({pa, pb, pc})),
               n_right = normalized(face_normal({pb, pa, pd}));
    const double before = std::min(min_angle({pa, pb, pc}), min_angle({pb, pa, pd}));
    double worst = 180;
    for (int k = 0; k < 4; ++k) {
      const Vec3 n = face_normal(after[k]);
      if (!(norm(n) > 0) || dot(normalized(n), k < 2 ? n_left : n_right) < 0.5) return false;
      worst = std::min(worst, min_angle(after[k]));
    }
    if (!(worst > before)) return false;
    if (index_) {
      const int v = static_cast<int>(m_.n_vertices());
      index_->move_vertex(v, at);
      const std::vector<int> skip{m_.face_handle(h).idx(), m_.face_handle(o).idx()};
      const std::vector<Triangle> ts{{a.idx(), v, c.idx()},
                                     {v, b.idx(), c.idx()},
                                     {b.idx(), v, d.idx()},
                                     {v, a.idx(), d.idx()}};
      if (index_->crosses_any(ts, skip)) return false;
    }
    const VH v = m_.split(e, at);
    m_.reset_vertex_state(v);
    m_.set_on_scan_cap(v, false);
    m_.edge_status(v) = found.status;
    m_.ed_position(v) = at;
    start_.resize(m_.n_vertices(), mid);
    bright_.resize(m_.n_vertices(), norm(bright) > 0 ? normalized(bright) : Vec3{});
    if (index_) {
      index_->move_vertex(v.idx(), at);
      for (const FaceHandle g : m_.vf_range(v)) index_->replace(g.idx(), m_.triangle(g));
    }
    return true;
  }

  // The smallest angle of the triangles around from and to, before and after collapsing h
  // into `at`.
  std::pair<double, double> collapse_angles(HH h, const Vec3& at) const {
    const VH from = m_.from_vertex_handle(h), to = m_.to_vertex_handle(h);
    const auto f_left = m_.face_handle(h), f_right = m_.face_handle(m_.opposite_halfedge_handle(h));
    double before = 180, after = 180;
    for (const VH v : {from, to})
      for (const FaceHandle f : m_.vf_range(v)) {
        before = std::min(before, min_angle(corners(m_, f)));
        if (f == f_left || f == f_right) continue;
        std::array<Vec3, 3> c = corners(m_, f);
        int k = 0;
        for (const VH w : m_.fv_range(f)) {
          if (w == from || w == to) c[k] = at;
          ++k;
        }
        after = std::min(after, min_angle(c));
      }
    return {before, after};
  }

  // A needle's short edge, collapsed the way that leaves the highest smallest angle around
  // it: both ends to the edge found from the midpoint (or to the midpoint), or one end into
  // the other, which stays where it is with its state. Where one end may not move, only the
  // other merges into it. On a boundary edge either end may go (the boundary is cut by its
  // corner's sagitta, under an edge of 4/5 of the target); a boundary corner (a turn over 60
  // degrees) and a scan cap's vertex are never removed. A fitted thin wall's vertex may be merged
  // into a neighbour: the one kept keeps its own fit (ch2 from a threshold: needles of 3 degrees
  // between wall vertices were left otherwise).
  bool try_collapse(HH h, VH must_go = VH()) {
    struct Choice {
      HH h;             // from(h) goes, to(h) is kept
      Vec3 at;          // where the kept vertex goes
      bool located;     // on the edge found from the midpoint
      bool kept_stays;  // the kept vertex does not move: its state holds
    };
    std::vector<Choice> choices;
    const VH a = m_.from_vertex_handle(h), b = m_.to_vertex_handle(h);
    if (is_hub(m_, a) || is_hub(m_, b)) return false;
    // A vertex that must go merges into a neighbour, which stays: the edge may be a full
    // target edge long, and half way along it is off the edge.
    if (!must_go.is_valid() && may_move(a) && may_move(b)) {
      const Vec3 mid = (m_.point(a) + m_.point(b)) * 0.5;
      // Either end may be the one kept: D is measured from its start, the search uses its side.
      for (const HH g : {h, m_.opposite_halfedge_handle(h)}) {
        if (!collapse_keeps_manifold(m_, g)) continue;
        const VH kept = m_.to_vertex_handle(g);
        if (on_edge(a) && on_edge(b))
          if (const auto located = relocate(kept, mid, 0.5 * norm(m_.point(a) - m_.point(b))))
            if (within_capture(kept, *located)) choices.push_back({g, *located, true, false});
        if (within_capture(kept, mid)) choices.push_back({g, mid, false, false});
      }
    }
    const bool boundary_edge = m_.is_boundary(m_.edge_handle(h));
    auto removable = [&](VH v) {
      if (m_.on_scan_cap(v)) return false;
      if (!m_.is_boundary(v)) return true;
      return boundary_edge && !on_fitted_wall(v) &&
             (v == must_go || boundary_bend(m_, v) < kMaxBoundaryBendRad);
    };
    for (const HH g : {h, m_.opposite_halfedge_handle(h)}) {
      const VH goes = m_.from_vertex_handle(g);
      // A spike's (or a valence-3 corner's) collapse removes it: its neighbour dragged out to it
      // would keep the shape.
      if (must_go.is_valid() && goes != must_go) continue;
      if (removable(goes) && collapse_keeps_manifold(m_, g))
        choices.push_back({g, m_.point(m_.to_vertex_handle(g)), false, true});
    }
    const Choice* best = nullptr;
    double best_after = 0;
    for (const Choice& c : choices) {
      const auto [before, after] = collapse_angles(c.h, c.at);
      // Ties go to the earlier choice: on the edge before off it.
      if (!(after > before) || (best && !(after > best_after))) continue;
      if (!collapse_keeps_geometry(m_, c.h, c.at,
                                   {kEdgeGrowth * longest_around(c.h), kMaxTurnDeg, 0.2}))
        continue;
      if (index_ && collapse_crosses(m_, c.h, c.at, *index_)) continue;
      best = &c;
      best_after = after;
    }
    if (!best) return false;
    const VH kept = collapse_edge(m_, best->h, best->at, index_.get());
    if (best->located) {
      m_.ed_position(kept) = best->at;
    } else if (!best->kept_stays) {
      m_.reset_vertex_state(kept);  // half way between two edge points, not on the edge
    }
    return true;
  }

  bool on_fitted_wall(VH v) const {
    return m_.edge_status(v) == EdgeStatus::ThinWall || !std::isnan(m_.wall_thickness_mm(v));
  }

  // The longest edge at either end of h, or RM's split threshold if that is longer.
  double longest_around(HH h) const {
    double longest = 4.0 / 3.0 * p_.target_edge_mm;
    for (const VH v : {m_.from_vertex_handle(h), m_.to_vertex_handle(h)})
      for (const VH w : m_.vv_range(v))
        longest = std::max(longest, norm(m_.point(w) - m_.point(v)));
    return longest;
  }

  // A spike of the open boundary: a boundary vertex in this one triangle only, whose angle
  // there is under the target, standing at most one target edge off the triangle's third edge.
  // It is the sharpest of corners, yet no triangulation that keeps it meets the target (the rims
  // of holes the repair left open on ch2 decimations: 14 and 19 degrees), so the triangle goes
  // with it, its two boundary edges merging the spike into a neighbour, which stays where it is;
  // the boundary then runs along the third edge, at most a target edge back.
  VH spike_of(FaceHandle f) const {
    for (const HH h : m_.fh_range(f)) {
      const VH v = m_.to_vertex_handle(h);
      if (!m_.is_boundary(v) || m_.valence(v) != 2) continue;
      const Vec3 p = m_.point(v);
      const Vec3 a = m_.point(m_.from_vertex_handle(h)) - p,
                 b = m_.point(m_.to_vertex_handle(m_.next_halfedge_handle(h))) - p;
      if (!(norm(a) > 0 && norm(b) > 0)) continue;
      const double cosine = std::clamp(dot(a, b) / (norm(a) * norm(b)), -1.0, 1.0);
      const double height = norm(cross(a, b)) / norm(b - a);  // off the third edge
      if (std::acos(cosine) * 180 / M_PI < target_.deg && height <= p_.target_edge_mm) return v;
    }
    return VH();
  }

  // An inner corner of valence 3: its three triangles split one at a point, and share out its
  // three angles, so that their smallest angle is 30 degrees at best (at the triangle's
  // centroid), a few tenths under once ED has moved it (the bench's 512^3 scene with a 30-degree
  // target: such a vertex held the mesh at 29.4 for cycles, every move of it "no better place").
  // Merged into a neighbour, which stays, it leaves the triangle over its three neighbours
  // (not at a tip: is_removable_valence_three).
  VH inner_valence_three_corner(FaceHandle f) const {
    for (const VH v : m_.fv_range(f))
      if (is_removable_valence_three(m_, v)) return v;
    return VH();
  }

  int collapse_needles() {
    int collapses = 0;
    for (const FaceHandle f : faces_below()) {
      if (m_.status(f).deleted() || !below(m_, f, target_)) continue;
      // A spike's two edges are its triangle's, both on the boundary.
      const VH spike = spike_of(f);
      if (const VH goes = spike.is_valid() ? spike : inner_valence_three_corner(f);
          goes.is_valid()) {
        std::vector<HH> out;  // collected first: a collapse removes the vertex
        for (const HH h : m_.voh_range(goes)) out.push_back(h);
        const bool gone =
            std::any_of(out.begin(), out.end(), [&](HH h) { return try_collapse(h, goes); });
        collapses += gone;
        if (gone) continue;
      }
      const auto [shortest, length] = extreme_edge(f, false);
      // Short for the target or for the triangle, but never an edge RM would keep (4/5 of the
      // target): the merged vertex may be left off the edge by its sagitta.
      const double longest = extreme_edge(f, true).second;
      if (length < std::min(0.5 * std::max(p_.target_edge_mm, longest), 0.8 * p_.target_edge_mm))
        collapses += try_collapse(shortest);
    }
    return collapses;
  }

  bool try_move(VH v) {
    const bool slides = may_slide(v);
    if (!may_move(v) && !slides) return refuse(v, Refusal::Pinned);
    const Vec3 p = m_.point(v);
    Vec3 normal{0, 0, 0};
    double before = 180, edges = 0;
    int n = 0;
    for (const FaceHandle f : m_.vf_range(v)) {
      const auto c = corners(m_, f);
      normal = normal + face_normal(c);
      before = std::min(before, min_angle(c));
    }
    for (const VH w : m_.vv_range(v)) edges += norm(m_.point(w) - p), ++n;
    if (n < 3 || !(norm(normal) > 0)) return refuse(v, Refusal::NoGain);
    normal = normalized(normal);
    const Vec3 best =
        slides ? best_place_on_boundary(v, normal) : best_tangential_place(v, normal, edges / n);
    // A boundary vertex never goes to its ring's centroid: the boundary would retreat.
    const auto no_gain = [&] {
      return slides ? refuse(v, Refusal::NoGain) : unfold(v, normal, before);
    };
    if (!(ring_angle(v, best, normal) > before + 1e-6)) return no_gain();
    Refusal why = Refusal::NoGain;
    for (const double f : {1.0, 0.5, 0.25}) {
      const Vec3 step = (best - p) * f;
      const auto located = relocate(v, p + step, norm(step));
      if (!located) {
        why = std::max(why, Refusal::OffTheEdge);
        continue;
      }
      if (!within_capture(v, *located)) {
        why = std::max(why, Refusal::Capture);
        continue;
      }
      if (!(ring_angle(v, *located, normal) > before + 1e-6)) continue;
      if (index_ && moves_across(v, *located)) {
        why = std::max(why, Refusal::Crossing);
        continue;
      }
      place(v, *located);
      if (on_edge(v)) m_.ed_position(v) = *located;
      refuse(v, Refusal::None);
      return true;
    }
    if (why == Refusal::OffTheEdge && move_off_the_edge(v, best, normal, before)) return true;
    return why == Refusal::NoGain ? no_gain() : refuse(v, why);
  }

  // A vertex of the open boundary may slide along one of its two boundary edges (up to half way,
  // and at most kMaxSlideEdges target edges) where the boundary runs on at it (no corner, no scan
  // cap's vertex, no fitted wall, no hub, in two triangles at least): the rims of holes the
  // repair left open hold most of the triangles under the target on real decimations, and
  // pinned there none of them could be mended. The boundary then cuts the vertex's old bend
  // (under 60 degrees), so it retreats by less than the slide, as where RM collapses along it.
  bool may_slide(VH v) const {
    return m_.is_boundary(v) && m_.valence(v) >= 3 && !m_.on_scan_cap(v) && !on_fitted_wall(v) &&
           !is_hub(m_, v) && boundary_bend(m_, v) < kMaxBoundaryBendRad;
  }

  // The place on v's two boundary edges, within the slide's reach along each, that maximises
  // its ring's smallest angle (sixteenths of the reach).
  Vec3 best_place_on_boundary(VH v, const Vec3& normal) const {
    const Vec3 p = m_.point(v);
    Vec3 best = p;
    double score = ring_angle(v, p, normal);
    const auto [next, prev] = boundary_neighbours(m_, v);
    for (const VH w : {next, prev}) {
      const Vec3 edge = m_.point(w) - p;
      const double length = norm(edge);
      if (!(length > 0)) continue;
      const double reach = std::min(0.5 * length, kMaxSlideEdges * p_.target_edge_mm);
      for (int k = 1; k <= 16; ++k) {
        const Vec3 q = p + edge * (reach * k / 16.0 / length);
        const double sq = ring_angle(v, q, normal);
        if (sq > score) best = q, score = sq;
      }
    }
    return best;
  }

  // Where the detector finds no edge at the tangential place (a crowded edge, a maximum out
  // of its window), the vertex goes there all the same if that is within a tenth of a voxel
  // length of its ring's triangles, the surface the ED left there (ch2 from a threshold: the
  // last one to three triangles under 20 degrees after the repairs). Its state stays, and with
  // it the place the ED found: every later move must be found on an edge again or pass this
  // test again, and the next ED starts at the scale of the whole motion.
  bool move_off_the_edge(VH v, const Vec3& best, const Vec3& normal, double before) {
    const Vec3 p = m_.point(v);
    const double tolerance = kOffTheEdgeVoxels * detector_.voxel_length_mm();
    for (const double f : {1.0, 0.5, 0.25}) {
      const Vec3 at = p + (best - p) * f;
      if (!within_capture(v, at) || !(ring_angle(v, at, normal) > before + 1e-6)) continue;
      if (distance_to_ring(v, at) > tolerance) continue;
      if (index_ && moves_across(v, at)) continue;
      place(v, at);
      refuse(v, Refusal::None);
      return true;
    }
    return false;
  }

  // Puts v at `at` (moves_across has moved it in the index already) and registers the
  // triangles around it again.
  void place(VH v, const Vec3& at) {
    m_.set_point(v, at);
    if (index_)
      for (const FaceHandle g : m_.vf_range(v)) index_->replace(g.idx(), m_.triangle(g));
  }

  // The distance from `at` to the nearest triangle around v, v where it is.
  double distance_to_ring(VH v, const Vec3& at) const {
    double d = std::numeric_limits<double>::infinity();
    for (const FaceHandle f : m_.vf_range(v)) {
      const auto c = corners(m_, f);
      d = std::min(d, norm(at - closest_point_on_triangle(at, c[0], c[1], c[2])));
    }
    return d;
  }

  // Where the surface folds back at v (ED pulled neighbours onto different edges: layered
  // scalp, structures under the edge length), no place in the tangent plane helps. The
  // ring's centroid unfolds it, off the edge; taken (the full way, a half or a quarter)
  // only where a ring triangle has turned over 90 degrees from the ring's normal or the
  // vertex is off the edge anyway, and only when the ring's smallest angle rises and no more of its
  // triangles face against their mean normal than did (the move may not turn a triangle over; a
  // rule that every triangle face one way refused the unfolds that take CGAL's skull to 20
  // degrees).
  bool unfold(VH v, const Vec3& normal, double before) {
    bool folded = false;
    for (const FaceHandle f : m_.vf_range(v)) {
      const Vec3 n = face_normal(corners(m_, f));
      folded = folded || !(norm(n) > 0) || dot(normalized(n), normal) < 0;
    }
    // A vertex off the edge (merged at a midpoint, held back, never found) loses nothing there.
    if (!folded && on_edge(v)) return refuse(v, Refusal::NoGain);
    Vec3 centroid{0, 0, 0};
    int n = 0;
    for (const VH w : m_.vv_range(v)) centroid = centroid + m_.point(w), ++n;
    centroid = centroid * (1.0 / n);
    const Vec3 p = m_.point(v);
    Refusal why = Refusal::NoGain;
    const int folded_before = folded_over(v, p);
    for (const double f : {1.0, 0.5, 0.25}) {
      const Vec3 at = p + (centroid - p) * f;
      if (!(ring_angle(v, at, nullptr) > before + 1e-6)) continue;
      if (folded_over(v, at) > folded_before) continue;
      if (!within_capture(v, at)) {
        why = std::max(why, Refusal::Capture);
        continue;
      }
      if (index_ && moves_across(v, at)) {
        why = std::max(why, Refusal::Crossing);
        continue;
      }
      place(v, at);
      m_.reset_vertex_state(v);
      ++unfolds_;
      refuse(v, Refusal::None);
      return true;
    }
    return refuse(v, why);
  }

  // How many triangles around v, with v at `at`, face against their mean normal there.
  int folded_over(VH v, const Vec3& at) const {
    Vec3 mean{0, 0, 0};
    for (const FaceHandle f : m_.vf_range(v)) mean = mean + face_normal(corners(m_, f, v, at));
    int n = 0;
    for (const FaceHandle f : m_.vf_range(v))
      n += !(dot(face_normal(corners(m_, f, v, at)), mean) > 0);
    return n;
  }

  // Notes why v's move was refused (None: it was not); false.
  bool refuse(VH v, Refusal why) {
    if (refusal_.size() < m_.n_vertices()) refusal_.resize(m_.n_vertices(), Refusal::None);
    refusal_[v.idx()] = why;
    return false;
  }

  // Compass search in v's tangent plane for the place that maximises the ring's smallest
  // angle: eight directions, the step halved when none of them gains, from a quarter of the
  // mean edge down to a fiftieth of it.
  Vec3 best_tangential_place(VH v, const Vec3& normal, double mean_edge) const {
    const Vec3 any = std::abs(normal.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    const Vec3 u = normalized(cross(normal, any)), w = cross(normal, u);
    Vec3 at = m_.point(v);
    double score = ring_angle(v, at, normal);
    for (double step = 0.25 * mean_edge; step > 0.02 * mean_edge;) {
      Vec3 next = at;
      double next_score = score;
      for (int k = 0; k < 8; ++k) {
        const double a = k * M_PI / 4;
        const Vec3 q = at + (u * std::cos(a) + w * std::sin(a)) * step;
        const double sq = ring_angle(v, q, normal);
        if (sq > next_score) next = q, next_score = sq;
      }
      if (next_score > score + 1e-9)
        at = next, score = next_score;
      else
        step *= 0.5;
    }
    return at;
  }

  // The smallest angle of the triangles around v with v at `at`; -1 where a triangle would
  // turn against the ring's normal more than it does now (or past 60 degrees).
  double ring_angle(VH v, const Vec3& at, const Vec3& normal) const {
    return ring_angle(v, at, &normal);
  }
  // Without a normal (nullptr): -1 only where a triangle degenerates (the unfold's moves,
  // which turn triangles by design).
  double ring_angle(VH v, const Vec3& at, const Vec3* normal) const {
    double angle = 180;
    for (const FaceHandle f : m_.vf_range(v)) {
      const auto c1 = corners(m_, f, v, at);
      const Vec3 n1 = face_normal(c1);
      if (!(norm(n1) > 0)) return -1;
      if (normal) {
        const Vec3 n0 = face_normal(corners(m_, f));
        const double was = norm(n0) > 0 ? dot(normalized(n0), *normal) : -1;
        if (dot(normalized(n1), *normal) < std::min(0.5, was)) return -1;
      }
      angle = std::min(angle, min_angle(c1));
    }
    return angle;
  }

  bool moves_across(VH v, const Vec3& at) {
    std::vector<int> ring;
    std::vector<Triangle> ts;
    for (const FaceHandle f : m_.vf_range(v)) {
      ring.push_back(f.idx());
      ts.push_back(m_.triangle(f));
    }
    const Vec3 keep = index_->position(v.idx());
    index_->move_vertex(v.idx(), at);
    const bool crosses = index_->crosses_any(ts, ring);
    if (crosses) index_->move_vertex(v.idx(), keep);
    return crosses;
  }

  int move_vertices() {
    std::vector<VH> vertices;
    for (const FaceHandle f : faces_below())
      for (const VH v : m_.fv_range(f)) vertices.push_back(v);
    std::vector<char> seen(m_.n_vertices(), 0);
    int moves = 0;
    for (const VH v : vertices) {
      if (seen[v.idx()]) continue;
      seen[v.idx()] = 1;
      moves += try_move(v);
    }
    return moves;
  }

  Mesh& m_;
  const ScaleSpaceEdgeDetector& detector_;
  std::vector<Vec3> start_;  // where the ED started each vertex; a split's at its midpoint
  const AngleRepairParams& p_;
  const AngleTarget target_{p_.min_angle_deg};
  std::vector<Vec3> bright_;
  std::unique_ptr<TriangleIndex> index_;
  std::vector<Refusal> refusal_;  // by vertex number
  int unfolds_ = 0;
};

}  // namespace

AngleRepairNeed angle_repair_need(const Mesh& mesh, const AngleRepairParams& params) {
  AngleRepairNeed need;
  need.below = count_below(mesh, params.min_angle_deg);
  const double poor = std::max(params.max_fraction_below * static_cast<double>(mesh.n_faces()),
                               static_cast<double>(params.min_triangles_below));
  need.mend = need.below > 0 && need.below <= poor;
  return need;
}

AngleRepairStats repair_small_angles(Mesh& mesh, const ScaleSpaceEdgeDetector& detector,
                                     std::vector<Vec3>& ed_start, const AngleRepairParams& params) {
  if (!(params.min_angle_deg > 0) || !(params.target_edge_mm > 0))
    throw InvalidParameter("the angle repair needs a smallest-angle target and an edge length");
  if (ed_start.size() != mesh.n_vertices())
    throw std::logic_error("repair_small_angles: one start position per vertex");
  AngleRepairStats stats;
  const AngleRepairNeed need = angle_repair_need(mesh, params);
  stats.below_before = need.below;
  if (need.mend) {
    AngleRepair repair(mesh, detector, ed_start, params);
    repair.run(stats);
    repair.count_what_blocks(stats);
    stats.unfolds = repair.unfolds();
    ed_start = repair.starts();
  }
  if (stats.collapses > 0) {
    // The starts follow their vertices through the renumbering.
    OpenMesh::VPropHandleT<Vec3> start;
    mesh.add_property(start);
    for (const VertexHandle v : mesh.vertices()) mesh.property(start, v) = ed_start[v.idx()];
    mesh.garbage_collection();
    ed_start.resize(mesh.n_vertices());
    for (const VertexHandle v : mesh.vertices()) ed_start[v.idx()] = mesh.property(start, v);
    mesh.remove_property(start);
  }
  stats.below_after = count_below(mesh, params.min_angle_deg);
  return stats;
}

}  // namespace refine
