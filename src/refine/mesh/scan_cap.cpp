#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

#include "refine/mesh/hole_patch.h"
#include "refine/volume/volume.h"

namespace refine::hole_detail {
namespace {

// A face of the scan's box: the grid axis it is normal to, and its index there, the outer
// side of the border voxels (half a voxel beyond their centres, where an iso-surface of an
// object cut by the border closes when the world beyond counts as outside, as
// --init-threshold's does). Surface that touches the border without a hole in it, at the
// border voxels' centres, stays clear of the cap.
struct BoxFace {
  int axis = 0;
  double plane = 0;
  bool operator==(const BoxFace& o) const { return axis == o.axis && plane == o.plane; }
};

BoxFace nearest_face(const Volume& volume, const Vec3& world, double offset = 0.5) {
  const Vec3 q = volume.world_to_index(world);
  BoxFace best;
  double best_mm = INFINITY;
  for (int a = 0; a < 3; ++a) {
    const double high = volume.size()[a] - 1;
    const double low_mm = q[a] * volume.spacing()[a], high_mm = (high - q[a]) * volume.spacing()[a];
    if (low_mm < best_mm) best_mm = low_mm, best = {a, -offset};
    if (high_mm < best_mm) best_mm = high_mm, best = {a, high + offset};
  }
  return best;
}

Vec3 onto(const Volume& volume, const Vec3& world, const BoxFace& f, const BoxFace* g = nullptr) {
  Vec3 q = volume.world_to_index(world);
  q[f.axis] = f.plane;
  if (g) q[g->axis] = g->plane;
  return volume.index_to_world(q);
}

using Point2 = std::array<double, 2>;

// Millimetres within face f, along the two other grid axes.
Point2 in_face(const Volume& volume, const Vec3& world, const BoxFace& f) {
  const Vec3 q = volume.world_to_index(world);
  const int u = (f.axis + 1) % 3, v = (f.axis + 2) % 3;
  return {q[u] * volume.spacing()[u], q[v] * volume.spacing()[v]};
}

double cross2(const Point2& o, const Point2& a, const Point2& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

bool segments_cross(const Point2& a, const Point2& b, const Point2& c, const Point2& d) {
  return cross2(a, b, c) * cross2(a, b, d) < 0 && cross2(c, d, a) * cross2(c, d, b) < 0;
}

bool inside(const std::vector<Point2>& polygon, const Point2& p) {
  bool in = false;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Point2 &a = polygon[i], &b = polygon[j];
    if ((a[1] > p[1]) != (b[1] > p[1]) &&
        p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0])
      in = !in;
  }
  return in;
}

double signed_area(const std::vector<Point2>& polygon) {
  double a = 0;
  for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++)
    a += polygon[j][0] * polygon[i][1] - polygon[i][0] * polygon[j][1];
  return a / 2;
}

BoxFace main_face(const Polygon& loop, const Volume& volume, bool* only, double offset = 0.5) {
  std::vector<BoxFace> face;
  for (const Vec3& p : loop.at) face.push_back(nearest_face(volume, p, offset));
  BoxFace main = face[0];
  long most = 0;
  for (const BoxFace& f : face) {
    const long c = std::count(face.begin(), face.end(), f);
    if (c > most) most = c, main = f;
  }
  if (only) *only = most == static_cast<long>(face.size());
  return main;
}

bool simple(const std::vector<Point2>& ring) {
  const int n = static_cast<int>(ring.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours
      const Point2 &a = ring[i], &b = ring[(i + 1) % n], &c = ring[j], &d = ring[(j + 1) % n];
      if (cross2(a, b, c) * cross2(a, b, d) <= 0 && cross2(c, d, a) * cross2(c, d, b) <= 0)
        return false;
    }
  return true;
}

// A loop that zigzags along the cut (a jittered or decimated mesh) can cross itself once
// dropped onto the face: its image is smoothed along the loop, in the face, until it does not
// (loops over one face only). Gives up after a hundred rounds; the cap then fails its checks.
void untangle_in_face(const Volume& volume, const std::vector<BoxFace>& faces,
                      std::vector<Vec3>& at) {
  const int n = static_cast<int>(at.size());
  if (!std::all_of(faces.begin(), faces.end(), [&](const BoxFace& f) { return f == faces[0]; }))
    return;
  auto plane = [&] {
    std::vector<Point2> out;
    for (const Vec3& x : at) out.push_back(in_face(volume, x, faces[0]));
    return out;
  };
  for (int round = 0; round < 100 && !simple(plane()); ++round) {
    std::vector<Vec3> next(n);
    for (int i = 0; i < n; ++i)
      next[i] =
          onto(volume, (at[(i + n - 1) % n] + at[i] * 2.0 + at[(i + 1) % n]) * 0.25, faces[0]);
    at = std::move(next);
  }
}

std::uint64_t side_key(int a, int b) {
  return (std::uint64_t{static_cast<std::uint32_t>(a)} << 32) | static_cast<std::uint32_t>(b);
}

// A cap with holes in one face, cut into polygons without holes: each hole is joined to the
// polygon around it by two segments between corners (the shortest that cross no side, and the
// shortest of those from the far third of the hole), which cut the ring between them into two
// polygons; the holes left go with the polygon they lie in. No corner appears twice in one
// polygon, so every triangle of a triangulation is a triangle of the mesh.
bool cut_holes(const Polygon& outline, std::vector<Polygon> holes, const Volume& volume,
               const BoxFace& face, std::vector<Polygon>& out) {
  if (holes.empty()) {
    out.push_back(outline);
    return true;
  }
  auto plane = [&](const Polygon& p) {
    std::vector<Point2> pts;
    for (const Vec3& x : p.at) pts.push_back(in_face(volume, x, face));
    return pts;
  };
  std::stable_sort(holes.begin(), holes.end(), [](const Polygon& a, const Polygon& b) {
    return a.corners.size() > b.corners.size();
  });
  const Polygon hole = holes[0];
  holes.erase(holes.begin());
  const std::vector<Point2> ring = plane(outline), inner = plane(hole);
  // A hole of the cap runs the other way round (when its mesh is oriented like the outline's).
  if (signed_area(ring) * signed_area(inner) >= 0) return false;
  std::vector<std::vector<Point2>> others;
  for (const Polygon& h : holes) others.push_back(plane(h));
  auto clear = [&](const Point2& a, const Point2& b) {
    auto off = [&](const std::vector<Point2>& r) {
      for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
        if (segments_cross(a, b, r[j], r[i])) return false;
      return true;
    };
    return off(ring) && off(inner) &&
           std::all_of(others.begin(), others.end(), [&](const auto& r) { return off(r); });
  };
  const int n = static_cast<int>(ring.size()), m = static_cast<int>(inner.size());
  auto length = [&](int o, int h) {
    return std::hypot(ring[o][0] - inner[h][0], ring[o][1] - inner[h][1]);
  };
  auto shortest = [&](auto&& allowed) {
    std::pair<int, int> best{-1, -1};
    double best_d = INFINITY;
    for (int o = 0; o < n; ++o)
      for (int h = 0; h < m; ++h)
        if (length(o, h) < best_d && allowed(o, h) && clear(ring[o], inner[h]))
          best_d = length(o, h), best = {o, h};
    return best;
  };
  const auto [oa, ha] = shortest([](int, int) { return true; });
  if (oa < 0) return false;
  const auto [ob, hb] = shortest([&, oa = oa, ha = ha](int o, int h) {
    const int apart = std::min((h - ha + m) % m, (ha - h + m) % m);
    return o != oa && outline.corners[o] != outline.corners[oa] && 3 * apart >= m &&
           !segments_cross(ring[o], inner[h], ring[oa], inner[ha]);
  });
  if (ob < 0) return false;
  Polygon first, second;
  first.joined = second.joined = outline.joined;
  auto take = [](Polygon& into, const Polygon& from, int i) {
    into.corners.push_back(from.corners[i]);
    into.at.push_back(from.at[i]);
  };
  for (int i = oa;; i = (i + 1) % n) {  // outline a .. b, hole b .. a
    take(first, outline, i);
    if (i == ob) break;
  }
  for (int i = hb;; i = (i + 1) % m) {
    take(first, hole, i);
    if (i == ha) break;
  }
  for (int i = ob;; i = (i + 1) % n) {  // outline b .. a, hole a .. b
    take(second, outline, i);
    if (i == oa) break;
  }
  for (int i = ha;; i = (i + 1) % m) {
    take(second, hole, i);
    if (i == hb) break;
  }
  std::vector<Polygon> in_first, in_second;
  const std::vector<Point2> first_plane = plane(first);
  for (std::size_t k = 0; k < holes.size(); ++k)
    (inside(first_plane, others[k][0]) ? in_first : in_second).push_back(holes[k]);
  return cut_holes(first, in_first, volume, face, out) &&
         cut_holes(second, in_second, volume, face, out);
}

// A loop's needles (a corner whose sides meet at under kSpikeDeg in the cap's face, as
// decimation leaves on a rim that climbs the surface) are closed first by the triangle over
// them, where it winds as the cap does (a needle of the cap, not of the surface beyond the
// loop): dropped onto the face, a needle folds its collar over itself, and the strip from its
// tip can pass through the surface under it. An ear with a corner of any of the cap's loops
// (`corners`, in the face) inside it is left. The loop without them; their triangles go to
// `patch`, and `clipped_needles` counts them.
constexpr double kSpikeDeg = 20;

Polygon clip_spikes(const Polygon& loop, const Volume& volume, const BoxFace& face, int facing,
                    const std::vector<Point2>& corners, Patch& patch, int& clipped_needles) {
  Polygon p = loop;
  const auto inside_ear = [&](const Point2& a, const Point2& b, const Point2& c) {
    return std::any_of(corners.begin(), corners.end(), [&](const Point2& x) {
      if (x == a || x == b || x == c) return false;
      const double ab = cross2(a, b, x), bc = cross2(b, c, x), ca = cross2(c, a, x);
      return (ab > 0 && bc > 0 && ca > 0) || (ab < 0 && bc < 0 && ca < 0);
    });
  };
  const double min_cos = std::cos(kSpikeDeg * M_PI / 180);
  for (bool clipped = true; clipped && p.corners.size() > 3;) {
    clipped = false;
    const int n = static_cast<int>(p.corners.size());
    for (int i = 0; i < n; ++i) {
      const int a = (i + n - 1) % n, c = (i + 1) % n;
      const Point2 pa = in_face(volume, p.at[a], face), pb = in_face(volume, p.at[i], face),
                   pc = in_face(volume, p.at[c], face);
      const double ua = pa[0] - pb[0], va = pa[1] - pb[1], uc = pc[0] - pb[0], vc = pc[1] - pb[1];
      const double la = std::hypot(ua, va), lc = std::hypot(uc, vc);
      if (la <= 0 || lc <= 0 || (ua * uc + va * vc) / (la * lc) < min_cos) continue;
      if (cross2(pa, pb, pc) * facing <= 0 || (p.joined && p.joined(p.corners[a], p.corners[c])) ||
          inside_ear(pa, pb, pc))
        continue;
      patch.triangles.push_back({p.corners[a], p.corners[i], p.corners[c]});
      ++clipped_needles;
      p.corners.erase(p.corners.begin() + i);
      p.at.erase(p.at.begin() + i);
      if (static_cast<int>(p.side_normal.size()) == n) {
        p.side_normal.erase(p.side_normal.begin() + i);
        p.side_normal[(i + n - 2) % (n - 1)] = Vec3{};  // the ear's third side: a chord
      }
      clipped = true;
      break;
    }
  }
  return p;
}

}  // namespace

std::vector<std::vector<int>> group_cap_loops(const std::vector<Polygon>& loops,
                                              const Volume& volume) {
  const int n = static_cast<int>(loops.size());
  std::vector<BoxFace> face(n);
  std::vector<char> only(n);
  std::vector<std::vector<Point2>> plane(n);
  std::vector<double> size(n);
  for (int i = 0; i < n; ++i) {
    bool all = false;
    face[i] = main_face(loops[i], volume, &all);
    only[i] = all;
    for (const Vec3& x : loops[i].at) plane[i].push_back(in_face(volume, x, face[i]));
    size[i] = std::abs(signed_area(plane[i]));
  }
  // A loop wholly in one face lies in the cap of the smallest larger loop of that face around
  // it; inside an even number of loops it starts a cap of its own (an island in a hole).
  std::vector<int> container(n, -1), depth(n, 0);
  for (int i = 0; i < n; ++i) {
    if (!only[i]) continue;
    for (int j = 0; j < n; ++j) {
      if (j == i || !(face[j] == face[i]) || !(size[j] > size[i]) || !inside(plane[j], plane[i][0]))
        continue;
      ++depth[i];
      if (container[i] < 0 || size[j] < size[container[i]]) container[i] = j;
    }
  }
  std::vector<std::vector<int>> groups;
  std::vector<int> group_of(n, -1);
  for (int i = 0; i < n; ++i)
    if (depth[i] % 2 == 0) group_of[i] = static_cast<int>(groups.size()), groups.push_back({i});
  for (int i = 0; i < n; ++i)
    if (depth[i] % 2 == 1 && group_of[container[i]] >= 0)
      groups[group_of[container[i]]].push_back(i);
    else if (depth[i] % 2 == 1)
      groups.push_back({i});
  return groups;
}

bool cap_on_scan_border(const Polygon& outer_loop, const std::vector<Polygon>& hole_loops,
                        const Volume& volume, double target_mm, double offset_voxels,
                        CapShape shape, Patch& patch) {
  Patch out = patch;
  // The cap's triangles wind in its main face as the outer loop does.
  const BoxFace cap_face = main_face(outer_loop, volume, nullptr, offset_voxels);
  std::vector<Point2> outline;
  for (const Vec3& x : outer_loop.at) outline.push_back(in_face(volume, x, cap_face));
  const int winding = signed_area(outline) > 0 ? 1 : -1;
  std::vector<Point2> all_corners = outline;
  for (const Polygon& h : hole_loops)
    for (const Vec3& x : h.at) all_corners.push_back(in_face(volume, x, cap_face));
  int needles = 0;
  const auto clipped = [&](const Polygon& l) {
    return shape.clip_needles ? clip_spikes(l, volume, cap_face, winding, all_corners, out, needles)
                              : l;
  };
  const Polygon loop = clipped(outer_loop);
  std::vector<Polygon> loop_holes;
  for (const Polygon& h : hole_loops) loop_holes.push_back(clipped(h));
  if (shape.clip_needles && needles == 0) return false;  // the same as the cap without
  // With a collar, every corner of the loops first drops onto its face of the box, and a strip
  // of triangles joins the loop to its image there: the cap then lies in the faces, clear of
  // surface that runs close to the border between the loop's corners. Without, the cap's
  // triangles reach the loop's corners themselves: where loops run side by side (sheets split
  // apart at a non-manifold edge) their collars would touch.
  auto collar = [&](const Polygon& l, bool strip, std::vector<BoxFace>& faces, Polygon& flat) {
    const int m = static_cast<int>(l.corners.size());
    if (!strip) {
      flat = l;
      for (const Vec3& x : l.at) faces.push_back(nearest_face(volume, x, offset_voxels));
      return true;
    }
    flat.joined = l.joined;
    for (int i = 0; i < m; ++i) {
      const BoxFace f = nearest_face(volume, l.at[i], offset_voxels);
      const double q = volume.world_to_index(l.at[i])[f.axis];
      // The corner must lie inside its face by a quarter voxel, or the strip folds.
      if ((f.plane < 0 ? q - f.plane : f.plane - q) < 0.25) return false;
      flat.at.push_back(onto(volume, l.at[i], f));
      flat.side_normal.push_back(Vec3{});
      faces.push_back(f);
    }
    untangle_in_face(volume, faces, flat.at);
    for (int i = 0; i < m; ++i) flat.corners.push_back(out.add(flat.at[i]));
    for (int i = 0; i < m; ++i) {
      const int j = (i + 1) % m;
      const int ci = l.corners[i], cj = l.corners[j], pi = flat.corners[i], pj = flat.corners[j];
      if (norm(l.at[i] - flat.at[j]) <= norm(l.at[j] - flat.at[i])) {
        out.triangles.push_back({ci, cj, pj});
        out.triangles.push_back({ci, pj, pi});
      } else {
        out.triangles.push_back({ci, cj, pi});
        out.triangles.push_back({cj, pj, pi});
      }
    }
    return true;
  };
  std::vector<BoxFace> face;
  Polygon outer;
  if (!collar(loop, shape.outer_collar, face, outer)) return false;
  std::vector<Polygon> holes(loop_holes.size());
  for (std::size_t h = 0; h < holes.size(); ++h) {
    std::vector<BoxFace> hole_faces;
    if (!collar(loop_holes[h], shape.hole_collar, hole_faces, holes[h])) return false;
  }
  const int n = static_cast<int>(outer.corners.size());
  const BoxFace main = main_face(loop, volume, nullptr, offset_voxels);
  struct Piece {
    Polygon polygon;
    BoxFace face;
  };
  std::vector<Piece> pieces(1);
  pieces[0].face = main;
  pieces[0].polygon.joined = outer.joined;
  auto push = [&](Polygon& p, int id, const Vec3& at) {
    p.corners.push_back(id);
    p.at.push_back(at);
  };
  int start = 0;
  while (!(face[start] == main)) ++start;
  for (int t = 0; t < n;) {
    const int i = (start + t) % n;
    if (face[i] == main) {
      push(pieces[0].polygon, outer.corners[i], outer.at[i]);
      ++t;
      continue;
    }
    // A run off the main face, onto one adjacent face: closed along the box edge they share.
    const BoxFace side = face[i];
    if (side.axis == main.axis) return false;
    int end = t;
    while (end < n && !(face[(start + end) % n] == main)) {
      if (!(face[(start + end) % n] == side)) return false;
      ++end;
    }
    const int u = (start + t - 1 + n) % n, w = i, z = (start + end - 1) % n, x = (start + end) % n;
    const Vec3 in = onto(volume, (outer.at[u] + outer.at[w]) * 0.5, main, &side);
    const Vec3 out_point = onto(volume, (outer.at[z] + outer.at[x]) * 0.5, main, &side);
    const int k = std::max(1, static_cast<int>(std::lround(norm(out_point - in) / target_mm)));
    std::vector<int> seam;
    std::vector<Vec3> seam_at;
    for (int j = 0; j <= k; ++j) {
      const Vec3 p = in + (out_point - in) * (static_cast<double>(j) / k);
      seam.push_back(out.add(p));
      seam_at.push_back(p);
    }
    for (int j = 0; j <= k; ++j) push(pieces[0].polygon, seam[j], seam_at[j]);
    Piece run;
    run.face = side;
    run.polygon.joined = outer.joined;
    for (int r = t; r < end; ++r)
      push(run.polygon, outer.corners[(start + r) % n], outer.at[(start + r) % n]);
    for (int j = k; j >= 0; --j) push(run.polygon, seam[j], seam_at[j]);
    pieces.push_back(std::move(run));
    // Where the loop steps from one face to the other, a triangle joins it to the seam.
    out.triangles.push_back({outer.corners[u], outer.corners[w], seam[0]});
    out.triangles.push_back({outer.corners[z], outer.corners[x], seam[k]});
    t = end;
  }
  // The main face's polygon with the holes cut out.
  std::vector<Polygon> main_polygons;
  if (!cut_holes(pieces[0].polygon, holes, volume, main, main_polygons)) return false;
  pieces[0].polygon = main_polygons[0];
  for (std::size_t k = 1; k < main_polygons.size(); ++k) pieces.push_back({main_polygons[k], main});
  std::unordered_map<int, Vec3> corner_at;  // the loops' own corners, by vertex
  for (const Polygon* l : {&outer_loop})
    for (std::size_t i = 0; i < l->corners.size(); ++i) corner_at[l->corners[i]] = l->at[i];
  for (const Polygon& l : hole_loops)
    for (std::size_t i = 0; i < l.corners.size(); ++i) corner_at[l.corners[i]] = l.at[i];
  // Pieces share corners (the seams, the cuts to the holes): a piece joins none of them that
  // a piece filled before it joined.
  std::unordered_map<std::uint64_t, char> filled;
  auto undirected = [](int a, int b) { return side_key(std::min(a, b), std::max(a, b)); };
  const auto joined = [&filled, &undirected, mesh = outer.joined](int a, int b) {
    return (mesh && mesh(a, b)) || filled.count(undirected(a, b));
  };
  for (const Triangle& t : out.triangles)  // the collar's and the seams'
    for (int c = 0; c < 3; ++c) filled[undirected(t[c], t[(c + 1) % 3])] = 1;
  for (Piece& piece : pieces) {
    Polygon& p = piece.polygon;
    p.joined = joined;
    const std::size_t before = out.triangles.size();
    p.flat.clear();
    for (const Vec3& x : p.at) p.flat.push_back(in_face(volume, x, piece.face));
    p.side_normal.assign(p.corners.size(), Vec3{});  // the cap is flat: no dihedrals to weigh
    for (int id : fill_polygon(p, target_mm, out))
      out.new_positions[-1 - id] = onto(volume, out.new_positions[-1 - id], piece.face);
    // A cap folded within its own plane overlaps itself without crossing (coplanar triangles
    // never count as crossing): every triangle of the piece must face the way the first does.
    int facing = 0;
    for (std::size_t f = before; f < out.triangles.size(); ++f) {
      Vec3 q[3];
      for (int c = 0; c < 3; ++c) {
        const int id = out.triangles[f][c];
        q[c] = volume.world_to_index(id >= 0 ? corner_at.at(id) : out.new_positions[-1 - id]);
      }
      const double along = cross(q[1] - q[0], q[2] - q[0])[piece.face.axis];
      const int sign = along > 0 ? 1 : (along < 0 ? -1 : 0);
      if (sign == 0 || (facing != 0 && sign != facing)) return false;
      facing = sign;
      for (int c = 0; c < 3; ++c)
        filled[undirected(out.triangles[f][c], out.triangles[f][(c + 1) % 3])] = 1;
    }
  }
  patch = std::move(out);
  return true;
}

}  // namespace refine::hole_detail
