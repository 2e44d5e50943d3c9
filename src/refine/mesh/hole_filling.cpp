#include "refine/mesh/hole_filling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "refine/mesh/hole_patch.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_index.h"
#include "refine/volume/volume.h"

namespace refine {
using hole_detail::boundary_edges;
using hole_detail::BoundaryEdges;
using hole_detail::cap_on_scan_border;
using hole_detail::fill_polygon;
using hole_detail::group_cap_loops;
using hole_detail::loops_of;
using hole_detail::Patch;
using hole_detail::Polygon;
using hole_detail::unit_normal;
namespace {

// A hole whose patches cross the mesh is widened by up to this many rings of triangles.
constexpr int kMaxWideningRings = 2;

// The planes beyond the box of the scan's voxel centres that a cap's new vertices lie in: grid
// axis, side, and the index there in thousandths of a voxel.
using CapPlanes = std::set<std::array<long long, 3>>;
void add_cap_planes(const Patch& patch, const Volume& volume, CapPlanes& planes) {
  for (const Vec3& x : patch.new_positions) {
    const Vec3 u = volume.world_to_index(x);
    for (int a = 0; a < 3; ++a) {
      const int side = u[a] < 0 ? -1 : (u[a] > volume.size()[a] - 1 ? 1 : 0);
      if (side != 0) planes.insert({a, side, std::llround(1000 * u[a])});
    }
  }
}
bool shares_a_plane(const Patch& patch, const Volume& volume, const CapPlanes& planes) {
  CapPlanes own;
  add_cap_planes(patch, volume, own);
  return std::any_of(own.begin(), own.end(), [&](const auto& p) { return planes.count(p) > 0; });
}

}  // namespace

HoleFillStats fill_holes(TriangleSoup& mesh, const HoleFillParams& params) {
  HoleFillStats stats;
  const BoundaryEdges b = boundary_edges(mesh);
  struct Loop {
    Polygon polygon;  // the corners in the patch's order
    double target_mm = 0;
    bool at_border = false;
  };
  // The mesh's directed edges: which corners an edge joins already, and (growing with each
  // patch made) which edges a patch may not run the same way.
  std::unordered_set<std::uint64_t> used;
  used.reserve(3 * mesh.triangles.size());
  for (const Triangle& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) used.insert(directed_key(t[c], t[(c + 1) % 3]));
  const std::unordered_set<std::uint64_t> mesh_edges = used;
  const auto joined = [&mesh_edges](int u, int v) {
    return u >= 0 && v >= 0 &&
           (mesh_edges.count(directed_key(u, v)) || mesh_edges.count(directed_key(v, u)));
  };
  std::vector<Loop> loops;
  // `third(v)`: the third corner of the triangle on the boundary edge from v.
  auto loop_of = [&](const std::vector<int>& boundary, auto third,
                     std::function<bool(int, int)> joined_by) {
    Loop l;
    Polygon& p = l.polygon;
    // The patch runs each boundary edge the other way round: its corners in reverse.
    p.corners.assign(boundary.rbegin(), boundary.rend());
    p.joined = std::move(joined_by);
    const int n = static_cast<int>(p.corners.size());
    for (int s = 0; s < n; ++s) {
      // Side (corner s, corner s + 1) is the boundary edge corner s + 1 -> corner s.
      const int from = p.corners[(s + 1) % n], to = p.corners[s];
      const Vec3& f = mesh.positions[from];
      p.at.push_back(mesh.positions[to]);
      p.side_normal.push_back(unit_normal(f, mesh.positions[to], mesh.positions[third(from)]));
      l.target_mm += norm(mesh.positions[to] - f) / n;
    }
    return l;
  };
  for (const auto& boundary : loops_of(b)) {
    if (boundary.size() < 3) continue;
    Loop l = loop_of(
        boundary, [&b](int v) { return b.third.at(v); }, joined);
    Polygon& p = l.polygon;
    // Where the scan cuts the object, the loop runs along the border: some of it on the
    // border voxels' centres (within half a voxel), none of it farther in than D, or an edge
    // (a coarse mesh's loop zigzags along the cut by up to one). A hole near the border of an
    // object the scan holds whole is no cut.
    if (params.volume) {
      const double reach = std::max(params.border_reach_mm, l.target_mm);
      double nearest = INFINITY, farthest = -INFINITY;
      for (const Vec3& x : p.at) {
        const double d = params.volume->distance_inside_grid_mm(x);
        nearest = std::min(nearest, d);
        farthest = std::max(farthest, d);
      }
      l.at_border = farthest <= reach && nearest <= 0.5 * params.volume->max_spacing();
    }
    loops.push_back(std::move(l));
  }
  // Each hole's patches, in the order they are tried.
  struct Candidate {
    std::vector<int> loops;  // indices into `loops`, the outer one first
    std::vector<Patch> patches;
    bool cap = false;
    int instead_of = -1;        // tried only if that candidate (a cap with holes) was not made
    std::vector<int> replaces;  // a widened hole's band of mesh triangles (widen_hole)
    int holes_closed = -1;      // a widened hole's: the holes in its band
    // A lid: the outer loop of loops inside it where no cap with holes is made, capped alone
    // over what closed them; tried after every other patch, once a patch closes each of these.
    std::vector<int> lid_over;
  };
  std::vector<Candidate> candidates;
  auto patches_of = [&](const Loop& l) {  // refined, then as triangulated
    std::vector<Patch> out(2);
    fill_polygon(l.polygon, l.target_mm, out[0]);
    fill_polygon(l.polygon, 0, out[1]);
    return out;
  };
  std::vector<int> at_border;
  std::vector<Polygon> border_polygons;
  for (int i = 0; i < static_cast<int>(loops.size()); ++i) {
    if (!loops[i].at_border) {
      candidates.push_back({{i}, patches_of(loops[i]), false, -1, {}, -1, {}});
      continue;
    }
    at_border.push_back(i);
    border_polygons.push_back(loops[i].polygon);
  }
  // A cap lies half a voxel beyond the border voxels' centres, or a voxel or two where
  // surface that runs along the border comes closer than that; with a collar first, without
  // where loops run side by side, and with holes, a collar on one kind of loop only (the strip
  // dropped from a hole's rim that climbs the surface can pass through the surface below it);
  // failing all those, the same with the loops' needles closed first.
  auto caps_of = [&](const Polygon& outer, const std::vector<Polygon>& holes, double target) {
    std::vector<Patch> out;
    std::vector<hole_detail::CapShape> shapes{{true, true, false}, {false, false, false}};
    if (!holes.empty()) shapes.insert(shapes.end(), {{true, false, false}, {false, true, false}});
    for (std::size_t k = 0, n = shapes.size(); k < n; ++k)
      shapes.push_back({shapes[k].outer_collar, shapes[k].hole_collar, true});
    for (const hole_detail::CapShape shape : shapes)
      for (const double offset : {0.5, 1.0, 2.0}) {
        Patch p;
        if (cap_on_scan_border(outer, holes, *params.volume, target, offset, shape, p))
          out.push_back(std::move(p));
      }
    return out;
  };
  if (params.volume)
    for (const auto& group : group_cap_loops(border_polygons, *params.volume)) {
      Candidate c{{}, {}, true, -1, {}, -1, {}};
      std::vector<Polygon> holes;
      for (int g : group) c.loops.push_back(at_border[g]);
      for (std::size_t g = 1; g < group.size(); ++g) holes.push_back(border_polygons[group[g]]);
      const Loop& outer = loops[c.loops[0]];
      c.patches = caps_of(outer.polygon, holes, outer.target_mm);
      const int group_candidate = c.patches.empty() ? -1 : static_cast<int>(candidates.size());
      if (group_candidate >= 0) candidates.push_back(c);
      if (group.size() == 1 && group_candidate >= 0) continue;
      // Each loop on its own where the cap with holes is not made (the loops inside may run the
      // outer one's way round: islands, another object's cut inside this one's; or that cap
      // crosses the mesh), and the outer loop last of all, as a lid over what closed them: a
      // tube cut there then ends under the lid (an airway closed at the cut) rather than the
      // mesh staying open. The lid is a candidate even without a patch, so that its loop counts
      // as open where neither is made.
      if (group.size() > 1)
        candidates.push_back({{c.loops[0]},
                              caps_of(outer.polygon, {}, outer.target_mm),
                              true,
                              group_candidate,
                              {},
                              -1,
                              {c.loops.begin() + 1, c.loops.end()}});
      for (std::size_t g = group.size() > 1 ? 1 : 0; g < c.loops.size(); ++g) {
        const int i = c.loops[g];
        Candidate alone{
            {i}, caps_of(loops[i].polygon, {}, loops[i].target_mm), true, group_candidate, {}, -1,
            {}};
        if (alone.patches.empty()) {  // no cap of that shape: an ordinary patch, not a cap
          alone.patches = patches_of(loops[i]);
          alone.cap = false;
        }
        candidates.push_back(std::move(alone));
      }
    }
  auto corners = [&](const Candidate& c) {
    std::size_t n = 0;
    for (int i : c.loops) n += loops[i].polygon.corners.size();
    return n;
  };
  // Every patch in one index with the mesh, at provisional vertex numbers, each patch's
  // triangles left out until it is made.
  std::vector<Vec3> positions = mesh.positions;
  std::vector<Triangle> all = mesh.triangles;
  struct Numbered {
    std::vector<Triangle> triangles;
    std::vector<int> faces;
  };
  std::vector<std::vector<Numbered>> numbered(candidates.size());
  // A patch's triangles at the provisional numbers of its new vertices from `base` on.
  auto numbered_patch = [&all](const Patch& patch, int base) {
    Numbered n;
    for (Triangle t : patch.triangles) {
      for (int& v : t) v = v >= 0 ? v : base - 1 - v;
      n.triangles.push_back(t);
      n.faces.push_back(static_cast<int>(all.size()));
      all.push_back(t);
    }
    return n;
  };
  for (std::size_t i = 0; i < candidates.size(); ++i)
    for (const Patch& patch : candidates[i].patches) {
      const int base = static_cast<int>(positions.size());
      positions.insert(positions.end(), patch.new_positions.begin(), patch.new_positions.end());
      numbered[i].push_back(numbered_patch(patch, base));
    }
  TriangleIndex index(positions, all);
  for (std::size_t f = mesh.triangles.size(); f < all.size(); ++f)
    index.remove(static_cast<int>(f));
  // A patch may not use an edge of the mesh or of a patch made before it the same way round
  // (or twice itself): the edge would be on three triangles, or its triangles would disagree
  // on the orientation; and every edge of it needs a triangle on its other side.
  // `edges`: the patch's directed edges, for the checks after this one and for `used`.
  auto closes = [&](const std::vector<Triangle>& ts, std::unordered_set<std::uint64_t>& edges) {
    for (const Triangle& t : ts)
      for (int k = 0; k < 3; ++k) {
        const std::uint64_t e = directed_key(t[k], t[(k + 1) % 3]);
        if (used.count(e) || !edges.insert(e).second) return false;
      }
    return std::all_of(edges.begin(), edges.end(), [&](std::uint64_t e) {
      const std::uint64_t back = (e << 32) | (e >> 32);
      return edges.count(back) || used.count(back);
    });
  };
  // Nor may it cross the mesh, a patch made before it or itself. Greedy, largest hole first:
  // two sheets split apart at a non-manifold edge have holes in the same place.
  // And it must close its loops: each side run the other way round (a patch whose polygon had
  // no triangulation is empty, or lacks a piece).
  auto covers = [&](const Candidate& c, const std::unordered_set<std::uint64_t>& edges) {
    for (int i : c.loops) {
      const std::vector<int>& l = loops[i].polygon.corners;
      for (std::size_t k = 0; k < l.size(); ++k)
        if (!edges.count(directed_key(l[k], l[(k + 1) % l.size()]))) return false;
    }
    return true;
  };
  auto fits = [&](const Candidate& c, const Numbered& n, std::unordered_set<std::uint64_t>& edges) {
    if (!closes(n.triangles, edges) || !covers(c, edges)) return false;
    // Triangle by triangle: a large patch's box would take in most of the mesh.
    for (const Triangle& t : n.triangles)
      if (index.crosses_any(t, {})) return false;
    for (std::size_t k = 0; k < n.faces.size(); ++k) index.replace(n.faces[k], n.triangles[k]);
    for (std::size_t k = 0; k < n.faces.size(); ++k)
      if (index.crosses_any(n.triangles[k], {n.faces[k]})) {
        for (int g : n.faces) index.remove(g);
        return false;
      }
    return true;
  };
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    return corners(candidates[x]) > corners(candidates[y]);
  });
  std::vector<int> made(candidates.size(), -1);
  std::vector<char> skipped(candidates.size(), 0);
  for (std::size_t i : order) {
    const int instead_of = candidates[i].instead_of;
    if (instead_of >= 0 && made[instead_of] >= 0) {
      skipped[i] = 1;
      continue;
    }
    if (!candidates[i].lid_over.empty()) continue;  // below, after the widened holes
    for (std::size_t k = 0; k < numbered[i].size() && made[i] < 0; ++k) {
      std::unordered_set<std::uint64_t> edges;
      if (!fits(candidates[i], numbered[i][k], edges)) continue;
      made[i] = static_cast<int>(k);
      used.insert(edges.begin(), edges.end());
    }
  }
  // A hole none of whose patches fits (most cross the mesh: decimation folds a hole's rim over
  // it): the triangles within one, then two rings of it go too (where they form a band around
  // it, taking in any other open holes there), and the band's rim is filled instead
  // (widen_hole). A loop at the scan's border is never taken in (it is a cap's, or stays open),
  // nor a triangle with a corner `params.pinned` names (a cap made before).
  hole_detail::HoleMap holes{std::vector<int>(mesh.positions.size(), -1),
                             {},
                             std::vector<char>(loops.size(), 0),
                             std::vector<char>(mesh.triangles.size(), 0)};
  std::vector<char>&closed = holes.closed, &gone = holes.gone;
  std::vector<char> replaced(mesh.triangles.size(), 0);  // by a widened hole's patch
  std::vector<char> in_band(loops.size(), 0);            // closed by a widened hole's patch
  std::vector<int> patched_by(loops.size(), -1);
  for (std::size_t l = 0; l < loops.size(); ++l) {
    for (const int v : loops[l].polygon.corners) holes.at_vertex[v] = static_cast<int>(l);
    holes.corners.push_back(loops[l].polygon.corners);
    closed[l] = loops[l].at_border;
  }
  if (params.pinned)
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
      for (const int c : mesh.triangles[f])
        if (params.pinned(mesh.positions[c])) gone[f] = 1;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (made[i] < 0) continue;
    const Candidate& c = candidates[i];
    if (c.loops.size() == 1 && !c.cap)
      patched_by[c.loops[0]] = static_cast<int>(i);
    else
      for (const int l : c.loops) closed[l] = 1;
  }
  // Takes candidate i's patch out of the mesh (`in` false) or puts it back.
  auto set_patch = [&](int i, int patch, bool in) {
    const Numbered& n = numbered[i][patch];
    for (std::size_t k = 0; k < n.faces.size(); ++k) {
      if (in)
        index.replace(n.faces[k], n.triangles[k]);
      else
        index.remove(n.faces[k]);
      const Triangle& t = n.triangles[k];
      for (int e = 0; e < 3; ++e) {
        const std::uint64_t key = directed_key(t[e], t[(e + 1) % 3]);
        if (in)
          used.insert(key);
        else
          used.erase(key);
      }
    }
  };
  std::optional<hole_detail::TriangleAdjacency> adjacency;
  // Fills the rim of a widened hole where a patch of it fits with the band gone; the band
  // stays where none does.
  auto try_widened = [&](const hole_detail::WidenedHole& w) {
    const std::unordered_set<int> band(w.replaced.begin(), w.replaced.end());
    const hole_detail::TriangleAdjacency* adj = &*adjacency;
    auto joined_around = [adj, band, &replaced](int u, int v) {  // by a triangle that stays
      if (u < 0 || v < 0) return false;
      for (const auto& [from, to] : {std::pair{u, v}, std::pair{v, u}}) {
        const int f = adj->triangle_along(from, to);
        if (f >= 0 && !replaced[f] && !band.count(f)) return true;
      }
      return false;
    };
    const Loop rim = loop_of(
        w.loop, [&w](int v) { return w.third.at(v); }, joined_around);
    Candidate wide{{static_cast<int>(loops.size())},
                   patches_of(rim),
                   false,
                   -1,
                   w.replaced,
                   static_cast<int>(w.holes.size()),
                   {}};
    loops.push_back(rim);
    std::vector<Numbered> numbers;
    for (const Patch& patch : wide.patches) {
      const int base = static_cast<int>(positions.size());
      for (const Vec3& x : patch.new_positions) {
        index.move_vertex(static_cast<int>(positions.size()), x);
        positions.push_back(x);
      }
      numbers.push_back(numbered_patch(patch, base));
    }
    std::vector<std::uint64_t> band_edges;
    for (const int f : w.replaced) {
      index.remove(f);
      const Triangle& t = mesh.triangles[f];
      for (int k = 0; k < 3; ++k) band_edges.push_back(directed_key(t[k], t[(k + 1) % 3]));
    }
    for (const std::uint64_t e : band_edges) used.erase(e);
    std::vector<std::pair<int, int>> taken_in;  // candidate, its patch
    for (const int l : w.holes)
      if (patched_by[l] >= 0) {
        taken_in.emplace_back(patched_by[l], made[patched_by[l]]);
        set_patch(patched_by[l], made[patched_by[l]], false);
        made[patched_by[l]] = -1;
      }
    for (std::size_t k = 0; k < numbers.size(); ++k) {
      std::unordered_set<std::uint64_t> edges;
      if (!fits(wide, numbers[k], edges)) continue;
      used.insert(edges.begin(), edges.end());
      candidates.push_back(std::move(wide));
      numbered.push_back(std::move(numbers));
      made.push_back(static_cast<int>(k));
      skipped.push_back(0);
      return true;
    }
    for (const auto& [i, patch] : taken_in) {
      set_patch(i, patch, true);
      made[i] = patch;
    }
    for (const int f : w.replaced) index.replace(f, mesh.triangles[f]);
    used.insert(band_edges.begin(), band_edges.end());
    loops.pop_back();
    return false;
  };
  for (const std::size_t i : order) {
    if (made[i] >= 0 || skipped[i] || candidates[i].cap || candidates[i].loops.size() != 1)
      continue;
    const int hole = candidates[i].loops[0];
    if (closed[hole] || patched_by[hole] >= 0) continue;
    if (!adjacency) adjacency.emplace(mesh);
    for (int rings = 1; rings <= kMaxWideningRings && !closed[hole]; ++rings) {
      const std::optional<hole_detail::WidenedHole> w =
          hole_detail::widen_hole(mesh, *adjacency, holes, hole, rings);
      if (!w) continue;
      if (try_widened(*w)) {
        for (const int l : w->holes) closed[l] = in_band[l] = 1, patched_by[l] = -1;
        closed.push_back(1);
        in_band.push_back(0);
        patched_by.push_back(-1);
        holes.corners.push_back(w->loop);
        for (const int v : w->loop) holes.at_vertex[v] = static_cast<int>(loops.size()) - 1;
        for (const int f : w->replaced) gone[f] = replaced[f] = 1;
      }
    }
  }
  // The lids, over loops all of which a patch closed, in none of the planes of the caps under
  // them: coplanar triangles never count as crossing, and the two would overlap.
  const auto made_over = [&](std::size_t j, int l) {  // candidate j made, and it closes loop l
    const std::vector<int>& own = candidates[j].loops;
    return made[j] >= 0 && std::find(own.begin(), own.end(), l) != own.end();
  };
  const auto loop_made = [&](int l) {
    if (in_band[l]) return true;
    for (std::size_t j = 0; j < candidates.size(); ++j)
      if (made_over(j, l)) return true;
    return false;
  };
  for (const std::size_t i : order) {
    const std::vector<int>& under = candidates[i].lid_over;
    if (under.empty() || skipped[i] || !std::all_of(under.begin(), under.end(), loop_made))
      continue;
    CapPlanes under_planes;
    for (std::size_t j = 0; j < candidates.size(); ++j)
      if (candidates[j].cap &&
          std::any_of(under.begin(), under.end(), [&](int l) { return made_over(j, l); }))
        add_cap_planes(candidates[j].patches[made[j]], *params.volume, under_planes);
    for (std::size_t k = 0; k < numbered[i].size() && made[i] < 0; ++k) {
      std::unordered_set<std::uint64_t> edges;
      if (shares_a_plane(candidates[i].patches[k], *params.volume, under_planes) ||
          !fits(candidates[i], numbered[i][k], edges))
        continue;
      made[i] = static_cast<int>(k);
      used.insert(edges.begin(), edges.end());
    }
  }
  std::vector<char> has_fallback(candidates.size(), 0);
  for (const Candidate& c : candidates)
    if (c.instead_of >= 0) has_fallback[c.instead_of] = 1;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const Candidate& c = candidates[i];
    const int loops_closed =
        c.holes_closed >= 0 ? c.holes_closed : static_cast<int>(c.loops.size());
    if (made[i] < 0 &&
        std::all_of(c.loops.begin(), c.loops.end(), [&](int l) { return in_band[l] != 0; }))
      continue;         // its loops closed by a widened hole's patch
    if (made[i] < 0) {  // its loops count where they were tried last
      if (!skipped[i] && !has_fallback[i]) stats.left_open += loops_closed;
      continue;
    }
    const Patch& patch = c.patches[made[i]];
    const int base = static_cast<int>(mesh.positions.size());
    for (std::size_t j = 0; j < patch.new_positions.size(); ++j) {
      mesh.positions.push_back(patch.new_positions[j]);
      if (c.cap) stats.cap_vertices.push_back(base + static_cast<int>(j));
    }
    for (Triangle t : patch.triangles) {
      for (int& v : t) v = v >= 0 ? v : base - 1 - v;
      mesh.triangles.push_back(t);
    }
    stats.filled += loops_closed;
    stats.capped += c.cap ? loops_closed : 0;
    stats.added_vertices += static_cast<int>(patch.new_positions.size());
    stats.added_triangles += static_cast<int>(patch.triangles.size());
    stats.widened += c.replaces.empty() ? 0 : 1;
    stats.replaced_triangles += static_cast<int>(c.replaces.size());
  }
  if (stats.replaced_triangles > 0)
    stats.dropped_vertices = hole_detail::drop_replaced(mesh, replaced, stats.cap_vertices);
  return stats;
}

}  // namespace refine
