#include "refine/mesh/crossing_excision.h"

#include <algorithm>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "refine/mesh/disk_excision.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/mesh/position_set.h"
#include "refine/mesh/topology.h"

namespace refine {
namespace {

constexpr int kMaxRings = 3;
// The local cuts are cheap: wider ones are tried before the whole mesh is repaired.
constexpr int kMaxDiskRings = 4;
// Cuts of single clusters tried, at most: each repairs and counts the crossings of the whole
// mesh, so on a large mesh fewer (kClusterTriangleBudget triangles over all tries, at least 4).
constexpr int kMaxClusterTries = 64;
constexpr double kClusterTriangleBudget = 4e6;
constexpr long kMaxIslandTriangles = 64;

// The triangles of the crossing pairs and `rings` rings of triangles around them (0: the pairs
// alone; wider, a hole a patch can pass the other sheet through).
std::vector<char> excised(const TriangleSoup& m, const std::vector<std::pair<int, int>>& pairs,
                          int rings) {
  std::vector<char> cut(m.triangles.size(), 0);
  for (const auto& [f, g] : pairs) cut[f] = cut[g] = 1;
  for (int r = 0; r < rings; ++r) {
    std::vector<char> corner(m.positions.size(), 0);
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      if (cut[t])
        for (const int c : m.triangles[t]) corner[c] = 1;
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
      for (const int c : m.triangles[t]) cut[t] = cut[t] || corner[c];
  }
  // The other triangles on side k (corners k, k + 1) of triangle t: one on a manifold mesh,
  // none on a hole's rim.
  const VertexTriangles at_vertex(m.triangles, m.positions.size());
  const auto across = [&](int t, int k, auto&& visit) {
    const int a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
    for (int i = at_vertex.first[a]; i < at_vertex.first[a + 1]; ++i) {
      const int g = at_vertex.around[i];
      const Triangle& u = m.triangles[g];
      if (g != t && (u[0] == b || u[1] == b || u[2] == b)) visit(g);
    }
  };
  const int n = static_cast<int>(m.triangles.size());
  // A triangle left with two or three of its edges on the cut (or one on the cut and another
  // on a hole) goes too: alone or as a flap in the hole, the hole's rim would run round it,
  // and its patch would be that triangle again, the other way round. (One on the cut and one
  // on an old hole joins the two holes; the checks below then take it as that hole grown.)
  for (bool grew = true; grew;) {
    grew = false;
    for (int t = 0; t < n; ++t) {
      if (cut[t]) continue;
      int cut_sides = 0, open_sides = 0;
      for (int k = 0; k < 3; ++k) {
        bool open = true, on_cut = false;
        across(t, k, [&](int g) { open = false, on_cut = on_cut || cut[g]; });
        open_sides += open;
        cut_sides += on_cut;
      }
      if (cut_sides >= 1 && cut_sides + open_sides >= 2) cut[t] = grew = 1;
    }
  }
  // A piece the cut leaves apart from the rest of its component (an island inside a ring
  // of cut triangles, or one held by a single vertex, which the repair splits off) goes too,
  // where it is smaller than the cut and at most kMaxIslandTriangles: filled, it would be a
  // component of its own. A larger piece is the object's own (the cut then fails its checks).
  std::vector<int> piece(n);
  std::iota(piece.begin(), piece.end(), 0);
  const auto find = [&piece](int t) { return find_root(piece, t); };
  for (int t = 0; t < n; ++t)
    if (!cut[t])
      for (int k = 0; k < 3; ++k)
        across(t, k, [&](int g) {
          if (!cut[g]) piece[find(g)] = find(t);
        });
  int components = 0;
  const std::vector<int> component = vertex_components(m, &components);
  std::vector<long> size(n, 0);
  std::vector<int> largest(components, -1);  // by component: its largest piece
  for (int t = 0; t < n; ++t)
    if (!cut[t]) ++size[find(t)];
  for (int t = 0; t < n; ++t) {
    if (cut[t]) continue;
    const int p = find(t);
    int& l = largest[component[m.triangles[t][0]]];
    if (l < 0 || size[p] > size[l]) l = p;
  }
  const long cut_size = std::count(cut.begin(), cut.end(), 1);
  for (int t = 0; t < n; ++t) {
    if (cut[t]) continue;
    const int p = find(t);
    if (p != largest[component[m.triangles[t][0]]] && size[p] < cut_size &&
        size[p] <= kMaxIslandTriangles)
      cut[t] = 1;
  }
  return cut;
}

// The crossing pairs grouped by place: pairs whose triangles share a corner are one cluster
// (a fold, two sheets through each other), in the order of their first pair.
std::vector<std::vector<std::pair<int, int>>> crossing_clusters(
    const TriangleSoup& m, const std::vector<std::pair<int, int>>& pairs) {
  std::vector<int> parent(m.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&parent](int v) { return find_root(parent, v); };
  for (const auto& [f, g] : pairs)
    for (const int t : {f, g})
      for (const int c : m.triangles[t]) parent[find(c)] = find(m.triangles[f][0]);
  std::vector<std::vector<std::pair<int, int>>> clusters;
  std::vector<int> cluster_of(m.positions.size(), -1);
  for (const auto& pair : pairs) {
    int& k = cluster_of[find(m.triangles[pair.first][0])];
    if (k < 0) k = static_cast<int>(clusters.size()), clusters.emplace_back();
    clusters[k].push_back(pair);
  }
  return clusters;
}

std::vector<Vec3> centroids(const TriangleSoup& m,
                            const std::vector<std::pair<int, int>>& cluster) {
  std::vector<Vec3> out;
  for (const auto& [f, g] : cluster)
    for (const int t : {f, g}) {
      const Triangle& c = m.triangles[t];
      out.push_back((m.positions[c[0]] + m.positions[c[1]] + m.positions[c[2]]) / 3.0);
    }
  return out;
}

// A cut over the whole of a component would lose it, and the component count could still
// agree if another cut split a strip off; a cut over most of one (a small ball half through the
// object, its crossing band and the cap beyond it) would leave a stump closed by a patch: each
// component must keep more than half of its triangles.
bool every_component_keeps_most(const TriangleSoup& m, const std::vector<char>& cut) {
  int count = 0;
  const std::vector<int> component = vertex_components(m, &count);
  std::vector<long> kept(count, 0), all(count, 0);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    ++all[component[m.triangles[t][0]]];
    if (!cut[t]) ++kept[component[m.triangles[t][0]]];
  }
  for (int c = 0; c < count; ++c)
    if (all[c] > 0 && 2 * kept[c] <= all[c]) return false;
  return true;
}

// What each try is checked against: the mesh as untangled, summarised once.
struct Original {
  TopologySummary topology;
  int loops = 0;
  PositionSet open;  // the places of its boundary vertices
  PositionSet caps;  // of its scan-cap vertices
};

Original summarise(const TriangleSoup& m, const std::vector<char>& on_cap) {
  Original o;
  o.topology = summarize_topology(m);
  const std::vector<std::vector<int>> loops = boundary_loops(m);
  o.loops = static_cast<int>(loops.size());
  for (const auto& loop : loops)
    for (const int v : loop) o.open.insert(m.positions[v]);
  o.caps = PositionSet(m.positions, on_cap);
  return o;
}

// One try at cutting out `rings` rings around the crossing pairs; on success the mesh and
// flags are the result and `s` says what changed. The genus may fall by up to `max_handles`.
bool excise_rings(TriangleSoup& mesh, std::vector<char>& on_cap, const Original& original,
                  const HoleFillParams& fill, const std::vector<std::pair<int, int>>& pairs,
                  int rings, int max_handles, ExcisionStats& s) {
  const std::vector<char> cut = excised(mesh, pairs, rings);
  TriangleSoup trial{mesh.positions, {}};
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!cut[t]) trial.triangles.push_back(mesh.triangles[t]);
  s.removed_triangles = static_cast<int>(mesh.triangles.size() - trial.triangles.size());
  if (trial.triangles.empty() || !every_component_keeps_most(mesh, cut)) return false;
  // The cut's rim: where the kept triangles meet the cut ones.
  PositionSet rim;
  {
    std::vector<char> kept_corner(mesh.positions.size(), 0);
    for (const Triangle& t : trial.triangles)
      for (const int c : t) kept_corner[c] = 1;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
      if (cut[t])
        for (const int c : mesh.triangles[t])
          if (kept_corner[c]) rim.insert(mesh.positions[c]);
  }
  // The repair splits a vertex the cut left joining two fans, and fills the holes.
  RepairParams rp;
  rp.min_component_triangles = 0;
  rp.fill_holes = true;
  rp.holes = fill;
  // A hole of the cut may be widened (hole_filling.h), but not over a cap made before.
  rp.holes.pinned = [&original](const Vec3& p) { return original.caps.contains(p); };
  RepairStats repaired;
  try {
    repaired = repair_mesh(trial, rp, "excision");
  } catch (const std::exception&) {
    return false;
  }
  // Nothing but the cut (and the bands of its holes that were widened) may change: no weld, flip or
  // dropped piece elsewhere (a bowtie the cut left is split, which is what the repair is for here),
  // the same components and genus, or the genus less the handles allowed (a small component inside
  // the cut would go, a band cut around a tube would split it), and no new hole of the cut's rim
  // left open (a rim vertex split apart at a bowtie moves a tenth of an edge and is not found
  // there).
  if (repaired.merged_vertices || repaired.collapsed_degenerate || repaired.dropped_repeated ||
      repaired.dropped_duplicates || repaired.flipped_triangles || repaired.reversed_components ||
      repaired.dropped_components)
    return false;
  const TopologySummary topology = summarize_topology(trial);
  const std::vector<std::vector<int>> loops = boundary_loops(trial);
  // A loop with rim vertices newly on it is the cut's own hole left open, unless it also runs
  // along a hole that was open before: an old hole the patches could not close then, grown by
  // the cut (ch2's decimated surface: its crossings lie next to such a hole).
  for (const std::vector<int>& loop : loops) {
    bool rim_opened = false, old_hole = false;
    for (const int v : loop) {
      const Vec3& p = trial.positions[v];
      old_hole = old_hole || original.open.contains(p);
      rim_opened = rim_opened || (rim.contains(p) && !original.open.contains(p));
    }
    if (rim_opened && !old_hole) return false;
    s.holes_grown += rim_opened;
  }
  // The genus follows from the Euler characteristic, the components and the loops: with those
  // the same (or the loops fewer, old holes closed on the way), it says what the cut took.
  const int loops_after = static_cast<int>(loops.size());
  if (loops_after > original.loops) return false;
  const int handles_cut = original.topology.genus - topology.genus;
  if (topology.components != original.topology.components || handles_cut < 0 ||
      handles_cut > max_handles)
    return false;
  const int after = static_cast<int>(crossing_pairs(trial).size());
  if (after >= s.before) return false;
  // Vertices keep their places through the repair (the checks above), except a bowtie's,
  // which split_fans moves a tenth of the way into each fan: a cap vertex there loses its
  // flag (ED then searches it; the crossing guard still holds it).
  std::vector<char> cap = original.caps.flags(trial.positions);
  for (const int v : repaired.holes.cap_vertices) cap[v] = 1;
  s.removed_triangles += repaired.holes.replaced_triangles;  // the widened holes' bands
  s.open_loops = loops_after;
  s.after = after;
  s.added_triangles = repaired.holes.added_triangles;
  s.handles_cut = handles_cut;
  s.applied = true;
  mesh = std::move(trial);
  on_cap = std::move(cap);
  return true;
}

}  // namespace

ExcisionStats excise_crossings(TriangleSoup& mesh, std::vector<char>& on_cap,
                               const HoleFillParams& fill, bool may_cut_handles) {
  if (on_cap.size() != mesh.positions.size())
    throw std::logic_error("excise_crossings: one cap flag per vertex");
  ExcisionStats s;
  const std::vector<std::pair<int, int>> pairs = crossing_pairs(mesh);
  s.before = s.after = static_cast<int>(pairs.size());
  if (pairs.empty()) return s;
  // First each place where its cut is a set of disks, checked locally (disk_excision.h); then
  // the rest, checked by repairing the whole mesh: all places at once, a wider cut where a
  // narrow one would split a strip off or leave the patches no room.
  const Original original = summarise(mesh, on_cap);
  std::vector<std::pair<int, int>> left = pairs;
  const DiskExcisionStats disks = excise_crossing_disks(
      mesh, on_cap, crossing_clusters(mesh, pairs), kMaxDiskRings, may_cut_handles);
  s.disks = disks;
  const bool changed = disks.cut + disks.pairs_cut_alone > 0;
  if (changed) {
    left = crossing_pairs(mesh);
    s.after = static_cast<int>(left.size());
    s.removed_triangles = disks.removed_triangles;
    s.added_triangles = disks.added_triangles;
    s.open_loops = original.loops;
    s.handles_cut = disks.handles_cut;
    s.applied = true;
    if (left.empty()) return s;
  }
  // The local cuts' handles are the input's to the checks below.
  std::optional<Original> recut;
  if (changed) recut = summarise(mesh, on_cap);
  const Original& cut_locally = recut ? *recut : original;
  for (int rings = 1; rings <= kMaxRings; ++rings) {
    ExcisionStats trial;
    trial.before = s.after;
    if (excise_rings(mesh, on_cap, cut_locally, fill, left, rings, 0, trial)) {
      trial.before = s.before;
      trial.removed_triangles += s.removed_triangles;
      trial.added_triangles += s.added_triangles;
      trial.handles_cut += s.handles_cut;
      trial.disks = disks;
      return trial;
    }
  }
  // One place whose cut fails its checks (a hole no patch closes, a tube the band splits)
  // would keep every other from being cut: each cluster is then cut on its own, in turn, a
  // cut kept where it passes the same checks against the mesh as it then is.
  PositionSet failed;  // a cluster's triangles by centroid: they stay as they are
  const int max_tries = std::clamp(
      static_cast<int>(kClusterTriangleBudget / static_cast<double>(mesh.triangles.size())), 4,
      kMaxClusterTries);
  // The mesh is as the cuts above left it until a cluster is cut: its pairs and summary are
  // those of the first round.
  std::vector<std::pair<int, int>> now = std::move(left);
  std::optional<Original> after_cut;
  for (int tries = 0; tries < max_tries;) {
    const Original& current = after_cut ? *after_cut : cut_locally;
    bool cut_one = false;
    for (const std::vector<std::pair<int, int>>& cluster : crossing_clusters(mesh, now)) {
      const std::vector<Vec3> at = centroids(mesh, cluster);
      if (std::any_of(at.begin(), at.end(), [&](const Vec3& p) { return failed.contains(p); }))
        continue;
      if (++tries > max_tries) break;
      for (int rings = 0; rings <= kMaxRings && !cut_one; ++rings) {
        ExcisionStats trial;
        trial.before = static_cast<int>(now.size());
        if (!excise_rings(mesh, on_cap, current, fill, cluster, rings, may_cut_handles ? 1 : 0,
                          trial))
          continue;
        s.after = trial.after;
        s.removed_triangles += trial.removed_triangles;
        s.added_triangles += trial.added_triangles;
        s.open_loops = trial.open_loops;
        s.handles_cut += trial.handles_cut;
        s.applied = cut_one = true;
      }
      if (cut_one) break;  // the triangles are numbered afresh
      for (const Vec3& p : at) failed.insert(p);
    }
    if (!cut_one) break;
    now = crossing_pairs(mesh);
    after_cut = summarise(mesh, on_cap);
  }
  // The holes open before that the cuts made larger: loops of old and new boundary vertices.
  if (s.applied)
    for (const std::vector<int>& loop : boundary_loops(mesh)) {
      const auto old = [&](int v) { return original.open.contains(mesh.positions[v]); };
      s.holes_grown +=
          std::any_of(loop.begin(), loop.end(), old) && !std::all_of(loop.begin(), loop.end(), old);
    }
  return s;
}

}  // namespace refine
