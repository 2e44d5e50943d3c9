#include "refine/mesh/crossing_excision.h"

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"

namespace refine {
namespace {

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

}  // namespace

ExcisionStats excise_crossings(TriangleSoup& mesh, std::vector<char>& on_cap,
                               const HoleFillParams& fill) {
  if (on_cap.size() != mesh.positions.size())
    throw std::logic_error("excise_crossings: one cap flag per vertex");
  ExcisionStats s;
  const std::vector<std::pair<int, int>> pairs = crossing_pairs(mesh);
  s.before = s.after = static_cast<int>(pairs.size());
  if (pairs.empty()) return s;
  const std::vector<char> cut = excised(mesh, pairs, 1);
  TriangleSoup trial{mesh.positions, {}};
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!cut[t]) trial.triangles.push_back(mesh.triangles[t]);
  s.removed_triangles = static_cast<int>(mesh.triangles.size() - trial.triangles.size());
  if (trial.triangles.empty()) return s;
  // The repair splits a vertex the cut left joining two fans, and fills the holes.
  RepairParams rp;
  rp.min_component_triangles = 0;
  rp.fill_holes = true;
  rp.holes = fill;
  RepairStats repaired;
  try {
    repaired = repair_mesh(trial, rp, "excision");
  } catch (const std::exception&) {
    return s;
  }
  const int after = static_cast<int>(crossing_pairs(trial).size());
  const int open_before = static_cast<int>(boundary_loops(mesh).size());
  const int open_after = static_cast<int>(boundary_loops(trial).size());
  if (open_after > open_before || after >= s.before) return s;
  // Vertices keep their places through the repair: the caps' flags follow them there.
  std::map<std::array<double, 3>, char> cap_at;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v)
    if (on_cap[v]) cap_at[{mesh.positions[v].x, mesh.positions[v].y, mesh.positions[v].z}] = 1;
  std::vector<char> cap(trial.positions.size(), 0);
  for (std::size_t v = 0; v < trial.positions.size(); ++v)
    cap[v] = cap_at.count({trial.positions[v].x, trial.positions[v].y, trial.positions[v].z}) > 0;
  for (const int v : repaired.holes.cap_vertices) cap[v] = 1;
  s.after = after;
  s.added_triangles = repaired.holes.added_triangles;
  s.applied = true;
  mesh = std::move(trial);
  on_cap = std::move(cap);
  return s;
}

}  // namespace refine
