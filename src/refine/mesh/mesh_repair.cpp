#include "refine/mesh/mesh_repair.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "refine/core/errors.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair_detail.h"
#include "refine/mesh/topology.h"

namespace refine {
using repair_detail::EdgeFaces;
using repair_detail::orient;
using repair_detail::orient_closed_components;
namespace {

// Zero area, as validate_mesh defines it: twice the area below 1e-12 of the longest edge
// squared (a corner angle under about 1e-12 rad).
bool degenerate(const TriangleSoup& m, const Triangle& t) {
  const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  const double longest2 = std::max({sqrnorm(b - a), sqrnorm(c - b), sqrnorm(a - c)});
  return !(norm(cross(b - a, c - a)) > 1e-12 * longest2);
}

bool repeats(const Triangle& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
}

int root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Renumbers triangle corners through the union-find `parent`, drops the triangles that then
// repeat a vertex and returns how many.
int relabel(TriangleSoup& m, std::vector<int>& parent) {
  int dropped = 0;
  std::vector<Triangle> kept;
  kept.reserve(m.triangles.size());
  for (Triangle t : m.triangles) {
    for (int& c : t) c = root(parent, c);
    if (repeats(t))
      ++dropped;
    else
      kept.push_back(t);
  }
  m.triangles = std::move(kept);
  return dropped;
}

int weld_coincident(TriangleSoup& m, double tolerance, std::vector<int>& parent) {
  Vec3 lo = m.positions[0], hi = lo;
  for (const Vec3& p : m.positions)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  const double eps = std::max(tolerance * norm(hi - lo), 1e-300);
  auto key = [&](long long i, long long j, long long k) {
    return (static_cast<std::uint64_t>(i) * 73856093u) ^
           (static_cast<std::uint64_t>(j) * 19349663u) ^
           (static_cast<std::uint64_t>(k) * 83492791u);
  };
  std::unordered_multimap<std::uint64_t, int> cells;
  cells.reserve(m.positions.size());
  int merged = 0;
  for (int v = 0; v < static_cast<int>(m.positions.size()); ++v) {
    const Vec3& p = m.positions[v];
    const long long ci = static_cast<long long>(std::floor((p.x - lo.x) / eps));
    const long long cj = static_cast<long long>(std::floor((p.y - lo.y) / eps));
    const long long ck = static_cast<long long>(std::floor((p.z - lo.z) / eps));
    int found = -1;
    for (long long i = ci - 1; i <= ci + 1 && found < 0; ++i)
      for (long long j = cj - 1; j <= cj + 1 && found < 0; ++j)
        for (long long k = ck - 1; k <= ck + 1 && found < 0; ++k) {
          auto range = cells.equal_range(key(i, j, k));
          for (auto it = range.first; it != range.second; ++it)
            if (norm(m.positions[it->second] - p) <= eps) {
              found = it->second;
              break;
            }
        }
    if (found >= 0) {
      parent[v] = found;
      ++merged;
    } else {
      cells.emplace(key(ci, cj, ck), v);
    }
  }
  return merged;
}

// A zero-area triangle has a vertex on (or near) its longest edge, or two vertices nearly
// together: collapsing its shortest edge removes it and the sliver on its other side, and
// moves a vertex by at most that edge. Rounds, because a collapse can leave a neighbour flat.
int collapse_degenerates(TriangleSoup& m, std::vector<int>& parent, int& repeated) {
  int collapsed = 0;
  for (int round = 0; round < 10; ++round) {
    bool any = false;
    for (const Triangle& t : m.triangles) {
      Triangle r{root(parent, t[0]), root(parent, t[1]), root(parent, t[2])};
      if (repeats(r) || !degenerate(m, r)) continue;
      int best = 0;
      double shortest = INFINITY;
      for (int c = 0; c < 3; ++c) {
        const double l = norm(m.positions[r[(c + 1) % 3]] - m.positions[r[c]]);
        if (l < shortest) shortest = l, best = c;
      }
      const int a = r[best], b = r[(best + 1) % 3];
      parent[std::max(a, b)] = std::min(a, b);
      ++collapsed;
      any = true;
    }
    repeated += relabel(m, parent);
    if (!any) break;
  }
  return collapsed;
}

int drop_duplicates(TriangleSoup& m) {
  std::vector<std::pair<Triangle, int>> keys;
  keys.reserve(m.triangles.size());
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    Triangle k = m.triangles[f];
    std::sort(k.begin(), k.end());
    keys.emplace_back(k, static_cast<int>(f));
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> drop(m.triangles.size(), 0);
  int dropped = 0;
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) drop[keys[i].second] = 1, ++dropped;
  std::vector<Triangle> kept;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    if (!drop[f]) kept.push_back(m.triangles[f]);
  m.triangles = std::move(kept);
  return dropped;
}

// Around every vertex, triangles are one fan when they connect through edges of exactly two
// triangles. Every fan after the first gets a copy of the vertex: a vertex joining two cones
// becomes two vertices, and an edge on three or more triangles comes apart into sheets (each
// fan holds at most two of its triangles).
int split_fans(TriangleSoup& m) {
  const EdgeFaces faces(m);
  std::vector<std::vector<int>> around(m.positions.size());
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int c : m.triangles[f]) around[c].push_back(static_cast<int>(f));
  int added = 0;
  struct Renumber {
    int face, from, to;
  };
  std::vector<Renumber> renumber;
  for (int v = 0; v < static_cast<int>(around.size()); ++v) {
    const auto& fs = around[v];
    if (fs.size() < 2) continue;
    std::vector<int> parent(fs.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto local = [&](int f) {
      return static_cast<int>(std::lower_bound(fs.begin(), fs.end(), f) - fs.begin());
    };
    for (int f : fs)
      for (int w : m.triangles[f]) {
        if (w == v) continue;
        const auto on = faces.on(v, w);
        if (on.count == 2) parent[root(parent, local(on.first))] = root(parent, local(on.second));
      }
    std::unordered_map<int, int> copy_of_root;
    for (std::size_t i = 0; i < fs.size(); ++i) {
      const int r = root(parent, static_cast<int>(i));
      if (r == root(parent, 0)) continue;
      auto [it, fresh] = copy_of_root.emplace(r, -1);
      if (fresh) {
        it->second = static_cast<int>(m.positions.size());
        m.positions.push_back(m.positions[v]);
        ++added;
      }
      renumber.push_back({fs[i], v, it->second});
    }
  }
  // Applied after every vertex was decided on the input's edges, so that each decision sees
  // the same connectivity.
  std::vector<char> split(m.positions.size(), 0);
  for (const auto& r : renumber) {
    for (int& c : m.triangles[r.face])
      if (c == r.from) c = r.to;
    split[r.from] = split[r.to] = 1;
  }
  // The sheets still touch where they were joined, and touching is crossing (for CGAL too):
  // every copy moves a tenth of the way towards the centroid of its own fan, a few percent of
  // an edge, so that the sheets part.
  std::vector<Vec3> toward(m.positions.size());
  std::vector<int> count(m.positions.size(), 0);
  for (const Triangle& t : m.triangles) {
    const Vec3 c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
    for (int v : t)
      if (split[v]) toward[v] += c, ++count[v];
  }
  for (std::size_t v = 0; v < split.size(); ++v)
    if (split[v] && count[v])
      m.positions[v] += (toward[v] / static_cast<double>(count[v]) - m.positions[v]) * 0.1;
  return added;
}

// Returns the component of each surviving triangle.
std::vector<int> drop_small_components(TriangleSoup& m, const std::vector<int>& component,
                                       int min_triangles, RepairStats& stats) {
  const int n = component.empty() ? 0 : *std::max_element(component.begin(), component.end()) + 1;
  std::vector<int> size(n, 0);
  for (int c : component) ++size[c];
  const int largest = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<Triangle> kept;
  std::vector<int> kept_component;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const int c = component[f];
    if (c == largest || size[c] >= min_triangles) {
      kept.push_back(m.triangles[f]);
      kept_component.push_back(c);
    } else {
      ++stats.dropped_component_triangles;
    }
  }
  for (int c = 0; c < n; ++c) stats.dropped_components += c != largest && size[c] < min_triangles;
  m.triangles = std::move(kept);
  return kept_component;
}

bool has_coincident_vertices(const TriangleSoup& m) {
  std::vector<Vec3> p = m.positions;
  std::sort(p.begin(), p.end(), [](const Vec3& a, const Vec3& b) {
    return a.x != b.x ? a.x < b.x : (a.y != b.y ? a.y < b.y : a.z < b.z);
  });
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p[i] == p[i - 1]) return true;
  return false;
}

// The component of every triangle and, per component, whether it is closed; for a mesh that
// is a manifold already.
std::vector<int> triangle_components(const TriangleSoup& m, std::vector<char>& closed) {
  int count = 0;
  const std::vector<int> of_vertex = vertex_components(m, &count);
  std::vector<int> component(m.triangles.size());
  for (std::size_t f = 0; f < m.triangles.size(); ++f) component[f] = of_vertex[m.triangles[f][0]];
  closed.assign(count, 1);
  const std::vector<char> boundary =
      boundary_vertices(m.triangles, VertexTriangles(m.triangles, m.positions.size()));
  for (std::size_t v = 0; v < boundary.size(); ++v)
    if (boundary[v]) closed[of_vertex[v]] = 0;
  return component;
}

// The triangles of each closed component, given each triangle's component.
std::vector<std::vector<int>> faces_of_closed_components(const std::vector<int>& component,
                                                         const std::vector<char>& closed) {
  std::vector<std::vector<int>> faces_of(closed.size());
  for (std::size_t f = 0; f < component.size(); ++f)
    if (closed[component[f]]) faces_of[component[f]].push_back(static_cast<int>(f));
  std::vector<std::vector<int>> out;
  for (auto& f : faces_of)
    if (!f.empty()) out.push_back(std::move(f));
  return out;
}

}  // namespace

bool RepairStats::changed() const {
  return merged_vertices || collapsed_degenerate || dropped_repeated || dropped_duplicates ||
         split_vertices || flipped_triangles || reversed_components || dropped_components ||
         dropped_unreferenced || holes.filled || holes.left_open;
}

std::string RepairStats::summary() const {
  std::ostringstream s;
  const char* sep = "";
  auto item = [&](int n, const char* what) {
    if (n == 0) return;
    s << sep << n << ' ' << what;
    sep = ", ";
  };
  item(merged_vertices, "coincident vertices welded");
  item(collapsed_degenerate, "zero-area triangles collapsed");
  item(dropped_repeated, "triangles with a repeated vertex dropped");
  item(dropped_duplicates, "duplicate triangles dropped");
  item(split_vertices, "vertices added to split non-manifold vertices and edges");
  item(flipped_triangles, "triangles turned to agree with their neighbours");
  item(reversed_components, "closed components turned to face away from the solid");
  if (dropped_components)
    s << sep << dropped_components << " components under the size limit dropped ("
      << dropped_component_triangles << " triangles)",
        sep = ", ";
  item(dropped_unreferenced, "unused vertices dropped");
  if (holes.filled)
    s << sep << holes.filled << " holes filled (" << holes.capped
      << " of them capped where the scan cuts the object; " << holes.added_vertices
      << " vertices added)",
        sep = ", ";
  if (holes.widened)
    s << sep << holes.widened << " of the holes widened first, no patch of theirs fitting ("
      << holes.replaced_triangles << " triangles and " << holes.dropped_vertices
      << " vertices around them replaced)",
        sep = ", ";
  if (holes.left_open)
    s << sep << holes.left_open
      << " holes left open (no patch that crosses nothing and closes them)";
  return changed() ? s.str() : "nothing to repair";
}

RepairStats repair_mesh(TriangleSoup& m, const RepairParams& params, const std::string& source) {
  RepairStats stats;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int c : m.triangles[f])
      if (c < 0 || c >= static_cast<int>(m.positions.size()))
        throw InvalidInput(source + ": triangle " + std::to_string(f) + " has a bad index");
  if (m.triangles.empty()) throw InvalidInput(source + ": the mesh has no triangles");
  // Unused vertices first: a stray one far away (or not finite) must not set the welding
  // tolerance or fail the mesh.
  stats.dropped_unreferenced = remove_unreferenced_vertices(m);
  const int n = static_cast<int>(m.positions.size());
  for (int v = 0; v < n; ++v)
    if (!is_finite(m.positions[v]) || std::abs(m.positions[v].x) > 1e12 ||
        std::abs(m.positions[v].y) > 1e12 || std::abs(m.positions[v].z) > 1e12)
      throw InvalidInput(source + ": vertex " + std::to_string(v) +
                         " is not finite or beyond 1e12 mm");
  // A consistently oriented 2-manifold without coincident vertices needs only the steps on
  // whole components (specks, orientation of closed ones): one validation, as --strict costs.
  bool valid = !has_coincident_vertices(m);
  if (valid) {
    try {
      validate_mesh(m, source);
    } catch (const InvalidInput&) {
      valid = false;
    }
  }
  std::vector<char> closed;
  std::vector<int> component;
  if (valid) {
    component = triangle_components(m, closed);
  } else {
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    stats.merged_vertices = weld_coincident(m, params.merge_tolerance, parent);
    stats.dropped_repeated = relabel(m, parent);
    stats.collapsed_degenerate = collapse_degenerates(m, parent, stats.dropped_repeated);
    stats.dropped_duplicates = drop_duplicates(m);
    remove_unreferenced_vertices(m);  // the welded ones and those no triangle used
    if (m.triangles.size() < 4)
      throw InvalidInput(source +
                         ": fewer than 4 triangles are left after removing degenerate ones");
    stats.split_vertices = split_fans(m);
    component = orient(m, stats, source, closed);
  }
  // Specks go before the nesting test, which compares every pair of closed components.
  const std::vector<int> kept =
      drop_small_components(m, component, params.min_component_triangles, stats);
  orient_closed_components(m, faces_of_closed_components(kept, closed), stats);
  remove_unreferenced_vertices(m);  // those of the dropped components
  if (!valid) validate_mesh(m, source + " (after repair)");
  // Only an open component has holes (the orientation pass knows which are closed).
  const bool open = std::any_of(kept.begin(), kept.end(), [&](int c) { return !closed[c]; });
  if (params.fill_holes && open) {
    stats.holes = fill_holes(m, params.holes);
    if (stats.holes.filled) {
      // The components the patches closed face outward now, like the others (checked first:
      // triangle_components() reads closed components off a valid mesh; turning whole
      // components over keeps it valid).
      validate_mesh(m, source + " (after filling its holes)");
      std::vector<char> now_closed;
      const std::vector<int> of_face = triangle_components(m, now_closed);
      orient_closed_components(m, faces_of_closed_components(of_face, now_closed), stats);
    }
  }
  return stats;
}

}  // namespace refine
