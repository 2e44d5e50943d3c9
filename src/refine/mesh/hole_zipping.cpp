#include "refine/mesh/hole_zipping.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numeric>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/mesh/position_set.h"
#include "refine/mesh/triangle_index.h"

namespace refine {
namespace {

// Two boundary vertices this close, relative to the shorter of their shortest boundary
// edges, are the two sides of one slit: a round hole's rim has none (its vertices are an
// edge apart), and ED moves a welded vertex onto the edge from its midpoint anyway.
constexpr double kZipFraction = 1.0 / 3.0;
// A weld turns no triangle around it further than this (degrees): a slit's two sides lie
// side by side, and a weld that folds a triangle over is no zip.
constexpr double kMaxTurnDeg = 60;
// Rounds of welds (each recomputes the boundary): a slit closes from its closest pair in a
// few; this bounds a pathological rim.
constexpr int kMaxRounds = 32;

std::uint64_t key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

Vec3 triangle_normal(const Vec3& a, const Vec3& b, const Vec3& c) {
  return cross(b - a, c - a);
}

class Zipper {
 public:
  Zipper(TriangleSoup& m, std::vector<char>* flags)
      : m_(m), flags_(flags), around_(m.positions.size()), welded_away_(m.positions.size(), 0) {
    for (std::size_t f = 0; f < m_.triangles.size(); ++f)
      for (int c : m_.triangles[f]) around_[c].push_back(static_cast<int>(f));
    for (const Triangle& t : m_.triangles)
      for (int k = 0; k < 3; ++k) half_edges_.insert(key(t[k], t[(k + 1) % 3]));
  }

  HoleZipStats run() {
    for (int round = 0; round < kMaxRounds; ++round) {
      const std::vector<Candidate> candidates = close_pairs();
      if (candidates.empty()) break;
      std::vector<char> used(m_.positions.size(), 0);
      int welded = 0;
      for (const Candidate& c : candidates) {
        if (used[c.u] || used[c.w]) continue;
        if (!weld(c.u, c.w)) continue;
        used[c.u] = used[c.w] = 1;
        ++welded;
      }
      if (welded == 0) break;
    }
    if (stats_.welds > 0) drop_welded();
    return stats_;
  }

 private:
  struct Candidate {
    double distance;
    int u, w;
  };

  bool is_boundary_half_edge(int a, int b) const { return !half_edges_.count(key(b, a)); }

  // The vertices welded into others go; the rest keep their order.
  void drop_welded() {
    std::vector<int> number(m_.positions.size(), -1);
    int next = 0;
    for (std::size_t v = 0; v < m_.positions.size(); ++v)
      if (!welded_away_[v]) {
        number[v] = next;
        m_.positions[next] = m_.positions[v];
        if (flags_) (*flags_)[next] = (*flags_)[v];
        ++next;
      }
    m_.positions.resize(next);
    if (flags_) flags_->resize(next);
    for (Triangle& t : m_.triangles)
      for (int& c : t) c = number[c];
  }

  // Pairs of boundary vertices closer than kZipFraction of their shortest boundary edges,
  // closest first (ties by index: the same input gives the same welds).
  std::vector<Candidate> close_pairs() const {
    const std::size_t n = m_.positions.size();
    std::vector<double> shortest(n, std::numeric_limits<double>::infinity());
    for (const Triangle& t : m_.triangles)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (!is_boundary_half_edge(a, b)) continue;
        const double l = norm(m_.positions[a] - m_.positions[b]);
        shortest[a] = std::min(shortest[a], l);
        shortest[b] = std::min(shortest[b], l);
      }
    std::vector<int> rim;
    double smallest = std::numeric_limits<double>::infinity();
    Vec3 lo{smallest, smallest, smallest}, hi = lo * -1.0;
    for (std::size_t v = 0; v < n; ++v)
      if (std::isfinite(shortest[v]) && shortest[v] > 0) {
        rim.push_back(static_cast<int>(v));
        smallest = std::min(smallest, kZipFraction * shortest[v]);
        for (int a = 0; a < 3; ++a)
          lo[a] = std::min(lo[a], m_.positions[v][a]), hi[a] = std::max(hi[a], m_.positions[v][a]);
      }
    std::vector<Candidate> out;
    if (rim.size() < 2) return out;
    // Hash grids by radius class: class k holds the rim vertices whose radius (a third of their
    // shortest boundary edge) is at most the finest radius times 2^k, in cells that wide. A
    // pair's distance is under both radii, so it is found from its end of smaller radius in the
    // neighbouring cells of every class from that end's own up (each a few lookups), however
    // the rim's edge lengths are spread. Cells are counted from the rim's box, and the finest
    // radius is at least 1e-9 of the box's size, so cell indices stay small.
    const double size = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    const double finest = std::max(smallest, 1e-9 * size);
    if (!(finest > 0) || !std::isfinite(finest)) return out;
    constexpr int kMaxClass = 62;
    auto radius = [&](int v) { return kZipFraction * shortest[v]; };
    auto class_of = [&](int v) {
      return std::clamp(static_cast<int>(std::ceil(std::log2(radius(v) / finest))), 0, kMaxClass);
    };
    auto cell_of = [&](const Vec3& p, int k) {
      const double cell = std::ldexp(finest, k);
      return std::array<std::int64_t, 3>{
          static_cast<std::int64_t>(std::floor((p.x - lo.x) / cell)),
          static_cast<std::int64_t>(std::floor((p.y - lo.y) / cell)),
          static_cast<std::int64_t>(std::floor((p.z - lo.z) / cell))};
    };
    auto cell_key = [](const std::array<std::int64_t, 3>& c) {
      return static_cast<std::uint64_t>(c[0]) * 73856093u ^
             static_cast<std::uint64_t>(c[1]) * 19349663u ^
             static_cast<std::uint64_t>(c[2]) * 83492791u;
    };
    std::vector<std::unordered_map<std::uint64_t, std::vector<int>>> grids(kMaxClass + 1);
    int top = 0;
    for (const int v : rim) {
      const int k = class_of(v);
      grids[k][cell_key(cell_of(m_.positions[v], k))].push_back(v);
      top = std::max(top, k);
    }
    for (const int u : rim) {
      const double ru = radius(u);
      for (int k = class_of(u); k <= top; ++k) {
        if (grids[k].empty()) continue;
        const auto c = cell_of(m_.positions[u], k);
        for (std::int64_t dx = -1; dx <= 1; ++dx)
          for (std::int64_t dy = -1; dy <= 1; ++dy)
            for (std::int64_t dz = -1; dz <= 1; ++dz) {
              const auto it = grids[k].find(cell_key({c[0] + dx, c[1] + dy, c[2] + dz}));
              if (it == grids[k].end()) continue;
              for (const int w : it->second) {
                const double rw = radius(w);
                // From the end of smaller radius (ties: the lower index) only.
                if (w == u || rw < ru || (rw == ru && w < u)) continue;
                const double d = norm(m_.positions[u] - m_.positions[w]);
                if (d < ru) out.push_back({d, std::min(u, w), std::max(u, w)});
              }
            }
      }
    }
    // Cells that share a hash are met more than once: once per pair.
    std::sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) {
      return std::tie(a.distance, a.u, a.w) < std::tie(b.distance, b.u, b.w);
    });
    out.erase(std::unique(
                  out.begin(), out.end(),
                  [](const Candidate& a, const Candidate& b) { return a.u == b.u && a.w == b.w; }),
              out.end());
    return out;
  }

  // The triangles around u after w became u: one fan, each edge at u on at most two of them,
  // the two running opposite ways, and no two over the same three vertices.
  static bool one_consistent_fan(int u, const std::vector<Triangle>& ts) {
    std::vector<std::pair<int, int>> out_in;  // per triangle: the corners after and before u
    for (const Triangle& t : ts) {
      const int k = t[0] == u ? 0 : t[1] == u ? 1 : 2;
      out_in.push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
    }
    std::vector<int> outs, ins;
    for (const auto& [o, i] : out_in) outs.push_back(o), ins.push_back(i);
    std::sort(outs.begin(), outs.end());
    std::sort(ins.begin(), ins.end());
    if (std::adjacent_find(outs.begin(), outs.end()) != outs.end() ||
        std::adjacent_find(ins.begin(), ins.end()) != ins.end())
      return false;  // a half-edge twice: an edge on three triangles, or turned over
    for (std::size_t i = 0; i < out_in.size(); ++i)
      for (std::size_t j = i + 1; j < out_in.size(); ++j)
        if (out_in[i].first == out_in[j].second && out_in[i].second == out_in[j].first)
          return false;  // two triangles over the same corners
    // One fan: triangles joined where one's corner after u is another's before it.
    std::vector<int> parent(ts.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (std::size_t i = 0; i < out_in.size(); ++i)
      for (std::size_t j = 0; j < out_in.size(); ++j)
        if (i != j && out_in[i].first == out_in[j].second)
          parent[find(static_cast<int>(i))] = find(static_cast<int>(j));
    for (std::size_t i = 1; i < ts.size(); ++i)
      if (find(static_cast<int>(i)) != find(0)) return false;
    return true;
  }

  bool weld(int u, int w) {
    if (flags_ && ((*flags_)[u] || (*flags_)[w])) return false;  // a scan cap's stays as made
    const std::vector<int>& tu = around_[u];
    const std::vector<int>& tw = around_[w];
    for (const int f : tw)
      if (std::find(tu.begin(), tu.end(), f) != tu.end()) return false;  // an edge u-w
    std::vector<int> faces = tu;
    faces.insert(faces.end(), tw.begin(), tw.end());
    std::vector<Triangle> after;
    for (const int f : faces) {
      Triangle t = m_.triangles[f];
      for (int& c : t)
        if (c == w) c = u;
      after.push_back(t);
    }
    if (!one_consistent_fan(u, after)) return false;
    const Vec3 mid = (m_.positions[u] + m_.positions[w]) * 0.5;
    const double min_cos = std::cos(kMaxTurnDeg * M_PI / 180);
    for (std::size_t i = 0; i < faces.size(); ++i) {
      const Triangle& t0 = m_.triangles[faces[i]];
      const Vec3 n0 =
          triangle_normal(m_.positions[t0[0]], m_.positions[t0[1]], m_.positions[t0[2]]);
      auto at = [&](int c) { return c == u ? mid : m_.positions[c]; };
      const Triangle& t1 = after[i];
      const Vec3 n1 = triangle_normal(at(t1[0]), at(t1[1]), at(t1[2]));
      if (!(norm(n0) > 0) || !(norm(n1) > 0) || dot(n0, n1) < min_cos * norm(n0) * norm(n1))
        return false;
    }
    if (!index_) index_ = std::make_unique<TriangleIndex>(m_.positions, m_.triangles);
    TriangleIndex& index = *index_;
    const Vec3 keep_u = index.position(u), keep_w = index.position(w);
    index.move_vertex(u, mid);
    index.move_vertex(w, mid);
    const bool crosses = index.crosses_any(after, faces);
    index.move_vertex(w, keep_w);
    if (crosses) {
      index.move_vertex(u, keep_u);
      ++stats_.refused_crossing;
      return false;
    }
    // Made: the boundary edges at u and w that now run opposite ways are inner edges.
    int boundary_before = 0;
    for (const int f : faces)
      for (int k = 0; k < 3; ++k) {
        const Triangle& t = m_.triangles[f];
        boundary_before += is_boundary_half_edge(t[k], t[(k + 1) % 3]);
      }
    for (const int f : faces)
      for (int k = 0; k < 3; ++k) {
        const Triangle& t = m_.triangles[f];
        half_edges_.erase(key(t[k], t[(k + 1) % 3]));
      }
    for (std::size_t i = 0; i < faces.size(); ++i) {
      m_.triangles[faces[i]] = after[i];
      for (int k = 0; k < 3; ++k) half_edges_.insert(key(after[i][k], after[i][(k + 1) % 3]));
      index.replace(faces[i], after[i]);
    }
    int boundary_after = 0;
    for (const Triangle& t : after)
      for (int k = 0; k < 3; ++k) boundary_after += is_boundary_half_edge(t[k], t[(k + 1) % 3]);
    m_.positions[u] = mid;
    around_[u] = faces;
    around_[w].clear();
    welded_away_[w] = 1;
    ++stats_.welds;
    // Each zipped pair of half-edges was counted twice before and not after.
    stats_.closed_edges += (boundary_before - boundary_after) / 2;
    return true;
  }

  TriangleSoup& m_;
  std::vector<char>* flags_;
  std::vector<std::vector<int>> around_;  // triangles at each vertex
  std::vector<char> welded_away_;
  std::unordered_set<std::uint64_t> half_edges_;
  std::unique_ptr<TriangleIndex> index_;  // made at the first weld tried
  HoleZipStats stats_;
};

}  // namespace

HoleZipStats zip_slits(TriangleSoup& mesh, std::vector<char>* flags) {
  if (mesh.triangles.empty()) return {};
  return Zipper(mesh, flags).run();
}

std::optional<OpenHoleZipStats> zip_open_holes(TriangleSoup& mesh, std::vector<char>& on_cap,
                                               const HoleFillParams& fill, int crossings_before) {
  OpenHoleZipStats s;
  TriangleSoup trial = mesh;
  std::vector<char> cap = on_cap;
  s.zipped = zip_slits(trial, &cap);  // a closed mesh has no rim: nothing to weld
  if (s.zipped.welds == 0) return std::nullopt;
  s.loops_before = static_cast<int>(boundary_loops(mesh).size());
  // Caps are never welded: known by their places through the filling, which may drop vertices
  // around a hole it widens (never a cap's).
  const PositionSet caps(trial.positions, cap);
  auto is_cap = [&caps](const Vec3& p) { return caps.contains(p); };
  RepairParams rp;
  rp.min_component_triangles = 0;
  rp.fill_holes = true;
  rp.holes = fill;
  rp.holes.pinned = is_cap;
  RepairStats repaired;
  try {
    repaired = repair_mesh(trial, rp, "zipped holes");
  } catch (const std::exception&) {
    return std::nullopt;
  }
  // The filling and the turning outward of the components it closes, nothing else.
  if (repaired.merged_vertices || repaired.collapsed_degenerate || repaired.dropped_repeated ||
      repaired.dropped_duplicates || repaired.split_vertices || repaired.flipped_triangles ||
      repaired.dropped_components)
    return std::nullopt;
  s.filled = repaired.holes;
  s.reversed_components = repaired.reversed_components;
  s.crossings_after = static_cast<int>(crossing_pairs(trial).size());
  if (s.crossings_after > crossings_before) return std::nullopt;
  s.loops_after = static_cast<int>(boundary_loops(trial).size());
  cap = caps.flags(trial.positions);
  for (const int v : s.filled.cap_vertices) cap[v] = 1;
  mesh = std::move(trial);
  on_cap = std::move(cap);
  return s;
}

}  // namespace refine
