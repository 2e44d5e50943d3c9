#include "refine/mesh/crossing_excision.h"

#include <algorithm>
#include <array>
#include <set>
#include <stdexcept>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/mesh/topology.h"

namespace refine {
namespace {

constexpr int kMaxRings = 3;

// The triangles of the crossing pairs and `rings` rings of triangles around them: a hole wide
// enough for a patch to pass the other sheet.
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
  return cut;
}

using Point = std::array<double, 3>;

Point point(const Vec3& p) {
  return {p.x, p.y, p.z};
}

// A cut over the whole of a component would lose it, and the component count could still
// agree if another cut split a strip off: each component must keep something.
bool every_component_keeps_a_triangle(const TriangleSoup& m, const std::vector<char>& cut) {
  int count = 0;
  const std::vector<int> component = vertex_components(m, &count);
  std::vector<char> keeps(count, 0);
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    if (!cut[t]) keeps[component[m.triangles[t][0]]] = 1;
  return std::all_of(keeps.begin(), keeps.end(), [](char k) { return k != 0; });
}

// What each try is checked against: the mesh as untangled, summarised once.
struct Original {
  TopologySummary topology;
  int loops = 0;
  std::set<Point> open;  // the places of its boundary vertices
  std::set<Point> caps;  // of its scan-cap vertices
};

Original summarise(const TriangleSoup& m, const std::vector<char>& on_cap) {
  Original o;
  o.topology = summarize_topology(m);
  const std::vector<std::vector<int>> loops = boundary_loops(m);
  o.loops = static_cast<int>(loops.size());
  for (const auto& loop : loops)
    for (const int v : loop) o.open.insert(point(m.positions[v]));
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    if (on_cap[v]) o.caps.insert(point(m.positions[v]));
  return o;
}

// One try at cutting out `rings` rings around the crossing pairs; on success the mesh and
// flags are the result and `s` says what changed.
bool excise_rings(TriangleSoup& mesh, std::vector<char>& on_cap, const Original& original,
                  const HoleFillParams& fill, const std::vector<std::pair<int, int>>& pairs,
                  int rings, ExcisionStats& s) {
  const std::vector<char> cut = excised(mesh, pairs, rings);
  TriangleSoup trial{mesh.positions, {}};
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!cut[t]) trial.triangles.push_back(mesh.triangles[t]);
  s.removed_triangles = static_cast<int>(mesh.triangles.size() - trial.triangles.size());
  if (trial.triangles.empty() || !every_component_keeps_a_triangle(mesh, cut)) return false;
  // The cut's rim: where the kept triangles meet the cut ones.
  std::set<Point> rim;
  {
    std::vector<char> kept_corner(mesh.positions.size(), 0);
    for (const Triangle& t : trial.triangles)
      for (const int c : t) kept_corner[c] = 1;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
      if (cut[t])
        for (const int c : mesh.triangles[t])
          if (kept_corner[c]) rim.insert(point(mesh.positions[c]));
  }
  // The repair splits a vertex the cut left joining two fans, and fills the holes.
  RepairParams rp;
  rp.min_component_triangles = 0;
  rp.fill_holes = true;
  rp.holes = fill;
  // A hole of the cut may be widened (hole_filling.h), but not over a cap made before.
  rp.holes.pinned = [&original](const Vec3& p) { return original.caps.count(point(p)) > 0; };
  RepairStats repaired;
  try {
    repaired = repair_mesh(trial, rp, "excision");
  } catch (const std::exception&) {
    return false;
  }
  // Nothing but the cut (and the bands of its holes that were widened) may change: no weld, flip or
  // dropped piece elsewhere (a bowtie the cut left is split, which is what the repair is for here),
  // the same components and genus (a small component inside the cut would go, a band cut around a
  // tube would split it), and no new hole of the cut's rim left open (a rim vertex split apart at a
  // bowtie moves a tenth of an edge and is not found there).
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
      const Point p = point(trial.positions[v]);
      old_hole = old_hole || original.open.count(p) > 0;
      rim_opened = rim_opened || (rim.count(p) && !original.open.count(p));
    }
    if (rim_opened && !old_hole) return false;
    s.holes_grown += rim_opened;
  }
  // Each old hole the fill closed on the way (a disk) adds one to the Euler characteristic.
  const int loops_after = static_cast<int>(loops.size());
  if (loops_after > original.loops) return false;
  if (topology.components != original.topology.components ||
      topology.genus != original.topology.genus ||
      topology.euler_characteristic - original.topology.euler_characteristic !=
          original.loops - loops_after)
    return false;
  const int after = static_cast<int>(crossing_pairs(trial).size());
  if (after >= s.before) return false;
  // Vertices keep their places through the repair (the checks above), except a bowtie's,
  // which split_fans moves a tenth of the way into each fan: a cap vertex there loses its
  // flag (ED then searches it; the crossing guard still holds it).
  std::vector<char> cap(trial.positions.size(), 0);
  for (std::size_t v = 0; v < trial.positions.size(); ++v)
    cap[v] = original.caps.count(point(trial.positions[v])) > 0;
  for (const int v : repaired.holes.cap_vertices) cap[v] = 1;
  s.removed_triangles += repaired.holes.replaced_triangles;  // the widened holes' bands
  s.open_loops = loops_after;
  s.after = after;
  s.added_triangles = repaired.holes.added_triangles;
  s.applied = true;
  mesh = std::move(trial);
  on_cap = std::move(cap);
  return true;
}

}  // namespace

ExcisionStats excise_crossings(TriangleSoup& mesh, std::vector<char>& on_cap,
                               const HoleFillParams& fill) {
  if (on_cap.size() != mesh.positions.size())
    throw std::logic_error("excise_crossings: one cap flag per vertex");
  ExcisionStats s;
  const std::vector<std::pair<int, int>> pairs = crossing_pairs(mesh);
  s.before = s.after = static_cast<int>(pairs.size());
  if (pairs.empty()) return s;
  const Original original = summarise(mesh, on_cap);
  // A wider cut where a narrow one would split a strip off or leave the patches no room.
  for (int rings = 1; rings <= kMaxRings; ++rings) {
    ExcisionStats trial = s;
    if (excise_rings(mesh, on_cap, original, fill, pairs, rings, trial)) return trial;
  }
  return s;
}

}  // namespace refine
