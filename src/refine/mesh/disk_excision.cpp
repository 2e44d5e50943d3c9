#include "refine/mesh/disk_excision.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

#include "refine/mesh/hole_patch.h"
#include "refine/mesh/topology.h"
#include "refine/mesh/triangle_index.h"

namespace refine {
namespace {

using hole_detail::Patch;
using hole_detail::Polygon;

// A cut larger than this is no local repair (and its patch would stand far off the surface).
constexpr std::size_t kMaxCutTriangles = 4000;
constexpr double kOwnPlaceShare = 0.75;
// Regions a rim encloses taken into a cut, at most (each a rim fewer).
constexpr int kMaxEnclosedRegions = 4;

enum class Refusal {
  none,
  gone,
  too_large,
  at_hole,
  rim_not_simple,
  not_disks,
  no_patch,
  crossing
};

class DiskCutter {
 public:
  DiskCutter(TriangleSoup& mesh, std::vector<char>& on_cap)
      : m_(mesh),
        on_cap_(on_cap),
        alive_(mesh.triangles.size(), 1),
        in_cut_(mesh.triangles.size(), 0),
        at_(mesh.positions.size()),
        index_(mesh.positions, mesh.triangles) {
    for (std::size_t t = 0; t < m_.triangles.size(); ++t)
      for (const int c : m_.triangles[t]) at_[c].push_back(static_cast<int>(t));
    int count = 0;
    component_ = vertex_components(m_, &count);
    component_triangles_.assign(count, 0);
    for (const Triangle& t : m_.triangles) ++component_triangles_[component_[t[0]]];
  }

  // Cuts `place` with `rings` rings around it where that cut is a set of disks whose rims
  // take patches that cross nothing; else says why not (the mesh as it was).
  Refusal cut(const std::vector<std::pair<int, int>>& place, int rings, DiskExcisionStats& s) {
    std::vector<int> cut;
    const int first = component_[m_.triangles[place[0].first][0]];
    share_ = std::all_of(place.begin(), place.end(),
                         [&](const auto& p) {
                           return component_[m_.triangles[p.first][0]] == first &&
                                  component_[m_.triangles[p.second][0]] == first;
                         })
                 ? kOwnPlaceShare
                 : 0.5;
    Refusal r = select(place, rings, cut);
    if (r == Refusal::none) r = replace(cut, s);
    for (const int t : cut) in_cut_[t] = 0;
    return r;
  }

  bool any_alive(const std::vector<std::pair<int, int>>& place) const {
    return std::any_of(place.begin(), place.end(),
                       [&](const auto& p) { return alive_[p.first] && alive_[p.second]; });
  }

  // The mesh without the cut triangles and the vertices only they used.
  void finish() {
    if (std::all_of(alive_.begin(), alive_.end(), [](char a) { return a; })) return;
    std::vector<int> number(m_.positions.size(), -1);
    std::vector<Triangle> kept;
    for (std::size_t t = 0; t < m_.triangles.size(); ++t)
      if (alive_[t]) kept.push_back(m_.triangles[t]);
    std::vector<Vec3> positions;
    std::vector<char> cap;
    for (Triangle& t : kept)
      for (int& c : t) {
        if (number[c] < 0) number[c] = -2;  // used
      }
    for (std::size_t v = 0; v < number.size(); ++v)
      if (number[v] == -2) {
        number[v] = static_cast<int>(positions.size());
        positions.push_back(m_.positions[v]);
        cap.push_back(on_cap_[v]);
      }
    for (Triangle& t : kept)
      for (int& c : t) c = number[c];
    m_.positions = std::move(positions);
    m_.triangles = std::move(kept);
    on_cap_ = std::move(cap);
  }

 private:
  // The live triangle other than t on t's side k (corners k, k + 1); -1 on an open edge.
  // (Both look through the shorter of the two ends' lists: at a fan pole of valence N a cut's
  // growth would otherwise cost N per side.)
  int across(int t, int k) const {
    const Triangle& tri = m_.triangles[t];
    const int a = tri[k], b = tri[(k + 1) % 3];
    const bool a_shorter = at_[a].size() <= at_[b].size();
    const int other = a_shorter ? b : a;
    for (const int g : at_[a_shorter ? a : b]) {
      const Triangle& u = m_.triangles[g];
      if (g != t && (u[0] == other || u[1] == other || u[2] == other)) return g;
    }
    return -1;
  }
  // Whether a live triangle outside the cut runs u -> v (`directed`) or joins u and v.
  bool kept_edge(int u, int v, bool directed) const {
    const int n = static_cast<int>(at_.size());
    if (u < 0 || v < 0 || u >= n || v >= n) return false;
    for (const int g : at_[u].size() <= at_[v].size() ? at_[u] : at_[v]) {
      if (in_cut_[g]) continue;
      const Triangle& t = m_.triangles[g];
      const int k = corner_of(t, u);
      if (t[k] != u) continue;  // a triangle of v without u
      if (t[(k + 1) % 3] == v || (!directed && t[(k + 2) % 3] == v)) return true;
    }
    return false;
  }
  void add(int t, std::vector<int>& cut) {
    if (alive_[t] && !in_cut_[t]) in_cut_[t] = 1, cut.push_back(t);
  }
  std::vector<int> corners(const std::vector<int>& cut) const {
    std::vector<int> out;
    for (const int t : cut) out.insert(out.end(), m_.triangles[t].begin(), m_.triangles[t].end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // The place's live pairs, `rings` rings around them, and every triangle left with two
  // sides on the cut (its patch would be that triangle again, the other way round).
  Refusal select(const std::vector<std::pair<int, int>>& place, int rings, std::vector<int>& cut) {
    for (const auto& [f, g] : place)
      if (alive_[f] && alive_[g]) add(f, cut), add(g, cut);
    if (cut.empty()) return Refusal::gone;
    for (int r = 0; r < rings && cut.size() <= kMaxCutTriangles; ++r)
      for (const int c : corners(cut))
        for (const int g : at_[c]) add(g, cut);
    for (bool grew = true; grew && cut.size() <= kMaxCutTriangles;) {
      grew = false;
      for (const int c : corners(cut))
        for (const int g : at_[c]) {
          if (in_cut_[g] || cut.size() > kMaxCutTriangles) continue;
          int sides = 0;
          for (int k = 0; k < 3; ++k) {
            const int h = across(g, k);
            sides += h >= 0 && in_cut_[h];
          }
          if (sides >= 2) add(g, cut), grew = true;
        }
    }
    return most_kept(cut) ? Refusal::none : Refusal::too_large;
  }

  // At most kMaxCutTriangles, and each component keeps most of its triangles (a small ball's
  // cut could take all of it), or a quarter where the place is its own (a small blob folded
  // through itself: the patch makes a blob again, which ED puts on the edge).
  bool most_kept(const std::vector<int>& cut) const {
    if (cut.size() > kMaxCutTriangles) return false;
    std::unordered_map<int, long> taken;
    for (const int t : cut) ++taken[component_[m_.triangles[t][0]]];
    return std::all_of(taken.begin(), taken.end(), [&](const auto& c) {
      return static_cast<double>(c.second) < share_ * component_triangles_[c.first];
    });
  }

  // The cut's rim and what it says of the cut's pieces.
  struct Rim {
    // Per rim vertex the cut's side out of it that borders a kept triangle, that triangle,
    // and the cut triangle with that side.
    std::unordered_map<int, int> next, beyond, inside;
    std::vector<std::vector<int>> loops;
    std::vector<int> piece_of_loop;
    int pieces = 0;
    long chi = 0;  // of the open pieces (V - E + F of what goes)
    // A piece with k rims and g handles has chi 2 - 2g - k, and every piece has a rim (no cut
    // takes a whole component): chi one per piece says each is a disk; one less, that all are
    // but one annulus (two rims, chi 0: the band of a tube).
    bool disks() const { return chi == pieces; }
    bool one_band() const { return chi == pieces - 1; }
  };

  Refusal analyse(const std::vector<int>& cut, Rim& rim) const {
    rim = Rim{};
    long inner_sides = 0;
    std::vector<int> piece(cut.size());
    std::iota(piece.begin(), piece.end(), 0);
    std::unordered_map<int, int> slot;
    for (std::size_t i = 0; i < cut.size(); ++i) slot[cut[i]] = static_cast<int>(i);
    for (std::size_t i = 0; i < cut.size(); ++i) {
      const Triangle& t = m_.triangles[cut[i]];
      for (int k = 0; k < 3; ++k) {
        const int h = across(cut[i], k);
        if (h < 0) return Refusal::at_hole;
        if (in_cut_[h]) {
          ++inner_sides;
          piece[find_root(piece, static_cast<int>(i))] = find_root(piece, slot.at(h));
          continue;
        }
        // A vertex with two such sides (the rim touches itself) is no disk's rim.
        if (!rim.next.emplace(t[k], t[(k + 1) % 3]).second) return Refusal::rim_not_simple;
        rim.beyond[t[k]] = h;
        rim.inside[t[k]] = static_cast<int>(i);
      }
    }
    const std::vector<int> cut_corners = corners(cut);
    long inner_vertices = 0;
    for (const int c : cut_corners) {
      // A scan cap is the hole filler's to lay again (in the scan's border planes).
      if (on_cap_[c]) return Refusal::at_hole;
      inner_vertices += !rim.next.count(c);
    }
    for (std::size_t i = 0; i < cut.size(); ++i)
      rim.pieces += find_root(piece, static_cast<int>(i)) == static_cast<int>(i);
    std::unordered_set<int> walked;
    for (const int c : cut_corners) {
      if (!rim.next.count(c) || walked.count(c)) continue;
      std::vector<int> loop;
      for (int v = c; walked.insert(v).second; v = rim.next.at(v)) {
        loop.push_back(v);
        if (!rim.next.count(rim.next.at(v))) return Refusal::rim_not_simple;
      }
      if (loop.front() != c || rim.next.at(loop.back()) != c) return Refusal::rim_not_simple;
      rim.piece_of_loop.push_back(find_root(piece, rim.inside.at(c)));
      rim.loops.push_back(std::move(loop));
    }
    rim.chi = inner_vertices - inner_sides / 2 + static_cast<long>(cut.size());
    return Refusal::none;
  }

  // A piece with more than one rim (a band around a small ball the mesh crosses, a ring
  // around an island, a band around a tube with a blind end): the smallest region of kept
  // triangles that one of its rims encloses alone (the ball's smaller cap, the tube's end)
  // joins the cut, whose patch then closes the rest. False where none is smaller than the cut
  // may grow.
  bool take_enclosed(std::vector<int>& cut, const Rim& rim) {
    std::unordered_map<int, int> loops_of_piece;
    for (const int p : rim.piece_of_loop) ++loops_of_piece[p];
    const std::size_t room = kMaxCutTriangles > cut.size() ? kMaxCutTriangles - cut.size() : 0;
    std::vector<int> best;
    for (std::size_t l = 0; l < rim.loops.size(); ++l) {
      if (loops_of_piece[rim.piece_of_loop[l]] < 2) continue;
      std::vector<int> region{rim.beyond.at(rim.loops[l][0])};
      std::unordered_set<int> seen(region.begin(), region.end());
      const std::size_t limit = best.empty() ? room : best.size();
      for (std::size_t i = 0; i < region.size() && region.size() <= limit; ++i)
        for (int k = 0; k < 3; ++k) {
          const int h = across(region[i], k);
          if (h >= 0 && !in_cut_[h] && seen.insert(h).second) region.push_back(h);
        }
      if (region.size() <= limit && (best.empty() || region.size() < best.size()))
        best = std::move(region);
    }
    if (best.empty()) return false;
    const std::size_t size = cut.size();
    for (const int t : best) add(t, cut);
    if (most_kept(cut)) return true;
    for (std::size_t i = size; i < cut.size(); ++i) in_cut_[cut[i]] = 0;
    cut.resize(size);
    return false;
  }

  Refusal replace(std::vector<int>& cut, DiskExcisionStats& s) {
    Rim rim;
    for (int round = 0;; ++round) {
      const Refusal r = analyse(cut, rim);
      if (r != Refusal::none) return r;
      if (rim.disks() || round == kMaxEnclosedRegions || !take_enclosed(cut, rim)) break;
    }
    // A band around a tube through which the mesh crosses itself, where handles may be cut:
    // both ends closed, genus - 1, where the mesh stays one piece there (else the tube is a
    // neck, and cutting it would split the component).
    const bool handle = may_cut_handles_ && rim.one_band() && band_ends_joined(rim);
    if (!rim.disks() && !handle) return Refusal::not_disks;
    const std::unordered_map<int, int>& beyond = rim.beyond;
    const std::vector<std::vector<int>>& loops = rim.loops;

    // The patches, their new vertices numbered after the mesh's.
    const int base = static_cast<int>(m_.positions.size());
    std::vector<Vec3> new_positions;
    std::vector<Triangle> patch_triangles;
    for (const std::vector<int>& loop : loops) {
      Polygon p;
      p.corners = loop;  // the patch runs the rim the way the cut did
      p.joined = [this](int u, int v) { return kept_edge(u, v, false); };
      const int n = static_cast<int>(loop.size());
      double target = 0;
      for (int i = 0; i < n; ++i) {
        const int from = loop[i], to = loop[(i + 1) % n];
        p.at.push_back(m_.positions[from]);
        const Triangle& t = m_.triangles[beyond.at(from)];
        p.side_normal.push_back(
            hole_detail::unit_normal(m_.positions[t[0]], m_.positions[t[1]], m_.positions[t[2]]));
        target += norm(m_.positions[to] - m_.positions[from]) / n;
      }
      bool made = false;
      for (const double target_mm : {target, 0.0}) {
        Patch patch;
        hole_detail::fill_polygon(p, target_mm, patch);
        if (patch.triangles.empty()) continue;
        const int offset = base + static_cast<int>(new_positions.size());
        std::vector<Triangle> ts;
        for (Triangle t : patch.triangles) {
          for (int& v : t) v = v >= 0 ? v : offset - 1 - v;
          ts.push_back(t);
        }
        if (!closes(loop, ts)) continue;
        new_positions.insert(new_positions.end(), patch.new_positions.begin(),
                             patch.new_positions.end());
        patch_triangles.insert(patch_triangles.end(), ts.begin(), ts.end());
        made = true;
        break;
      }
      if (!made) return Refusal::no_patch;
    }
    if (!closes_together(patch_triangles)) return Refusal::no_patch;
    // No patch triangle may cross the mesh without the cut, another patch or its own.
    for (const int t : cut) index_.remove(t);
    for (std::size_t i = 0; i < new_positions.size(); ++i)
      index_.move_vertex(base + static_cast<int>(i), new_positions[i]);
    const int first_face = static_cast<int>(m_.triangles.size());
    bool crosses = std::any_of(patch_triangles.begin(), patch_triangles.end(),
                               [&](const Triangle& t) { return index_.crosses_any(t, {}); });
    if (!crosses) {
      for (std::size_t i = 0; i < patch_triangles.size(); ++i)
        index_.replace(first_face + static_cast<int>(i), patch_triangles[i]);
      for (std::size_t i = 0; i < patch_triangles.size() && !crosses; ++i)
        crosses = index_.crosses_any(patch_triangles[i], {first_face + static_cast<int>(i)});
      if (crosses)
        for (std::size_t i = 0; i < patch_triangles.size(); ++i)
          index_.remove(first_face + static_cast<int>(i));
    }
    if (crosses) {
      for (const int t : cut) index_.replace(t, m_.triangles[t]);
      return Refusal::crossing;
    }
    // Made: the cut goes, the patches join the mesh (each in its rim's component).
    for (const int t : cut) {
      --component_triangles_[component_[m_.triangles[t][0]]];
      alive_[t] = 0;
      for (const int c : m_.triangles[t]) {
        std::vector<int>& around = at_[c];
        around.erase(std::find(around.begin(), around.end(), t));
      }
    }
    for (const Vec3& p : new_positions) {
      m_.positions.push_back(p);
      on_cap_.push_back(0);
      component_.push_back(-1);
      at_.emplace_back();
    }
    for (const Triangle& t : patch_triangles) {
      const int f = static_cast<int>(m_.triangles.size());
      m_.triangles.push_back(t);
      alive_.push_back(1);
      in_cut_.push_back(0);
      for (const int c : t) at_[c].push_back(f);
    }
    // A patch's new vertices join the component of the mesh vertex its triangles reach.
    for (bool spread = true; spread;) {
      spread = false;
      for (const Triangle& t : patch_triangles) {
        int c = -1;
        for (const int v : t) c = std::max(c, component_[v]);
        for (const int v : t)
          if (component_[v] < 0 && c >= 0) component_[v] = c, spread = true;
      }
    }
    for (const Triangle& t : patch_triangles)
      if (component_[t[0]] >= 0) ++component_triangles_[component_[t[0]]];
    s.removed_triangles += static_cast<int>(cut.size());
    s.added_triangles += static_cast<int>(patch_triangles.size());
    s.handles_cut += !rim.disks();
    return Refusal::none;
  }

  // Whether the kept triangles beyond the band's two rims are joined other than through it:
  // a search from each end in turn, until they meet or one runs out (a neck's smaller end).
  bool band_ends_joined(const Rim& rim) {
    std::vector<int> ends;
    std::unordered_map<int, int> loops_of_piece;
    for (const int p : rim.piece_of_loop) ++loops_of_piece[p];
    for (std::size_t l = 0; l < rim.loops.size(); ++l)
      if (loops_of_piece[rim.piece_of_loop[l]] == 2) ends.push_back(static_cast<int>(l));
    if (ends.size() != 2) return false;
    if (side_.size() < m_.triangles.size()) side_.resize(m_.triangles.size(), 0);
    stamp_ += 2;
    std::vector<int> front[2];
    std::size_t next[2] = {0, 0};
    for (int e = 0; e < 2; ++e) {
      const int t = rim.beyond.at(rim.loops[ends[e]][0]);
      if (side_[t] == stamp_ + 1 - e) return true;
      side_[t] = stamp_ + e;
      front[e].push_back(t);
    }
    for (int e = 0;; e = 1 - e) {
      if (next[e] == front[e].size()) return false;
      const int t = front[e][next[e]++];
      for (int k = 0; k < 3; ++k) {
        const int h = across(t, k);
        if (h < 0 || in_cut_[h]) continue;
        if (side_[h] == stamp_ + 1 - e) return true;
        if (side_[h] != stamp_ + e) side_[h] = stamp_ + e, front[e].push_back(h);
      }
    }
  }

  // One loop's patch: every side of the loop run by it, the way the cut ran it; no other edge
  // of it joining two corners a kept triangle joins already (a third triangle on that edge),
  // none run twice.
  bool closes(const std::vector<int>& loop, const std::vector<Triangle>& ts) const {
    std::unordered_set<std::uint64_t> sides, edges;
    for (std::size_t i = 0; i < loop.size(); ++i)
      sides.insert(directed_key(loop[i], loop[(i + 1) % loop.size()]));
    for (const Triangle& t : ts)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (!edges.insert(directed_key(a, b)).second) return false;
        if (!sides.count(directed_key(a, b)) && kept_edge(a, b, false)) return false;
      }
    return std::all_of(sides.begin(), sides.end(), [&](std::uint64_t e) { return edges.count(e); });
  }
  // All patches together: no directed edge twice, and every edge with a triangle on its other
  // side (in a patch or kept).
  bool closes_together(const std::vector<Triangle>& ts) const {
    std::unordered_set<std::uint64_t> edges;
    for (const Triangle& t : ts)
      for (int k = 0; k < 3; ++k)
        if (!edges.insert(directed_key(t[k], t[(k + 1) % 3])).second) return false;
    for (const Triangle& t : ts)
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (!edges.count(directed_key(b, a)) && !kept_edge(b, a, true)) return false;
      }
    return true;
  }

  TriangleSoup& m_;
  std::vector<char>& on_cap_;
  std::vector<char> alive_, in_cut_;
  std::vector<std::vector<int>> at_;
  std::vector<int> component_;
  std::vector<long> component_triangles_;
  double share_ = 0.5;          // of a component's triangles a cut may take, less
  std::vector<unsigned> side_;  // band_ends_joined's marks: stamp_ + the end that reached it
  unsigned stamp_ = 0;
  bool may_cut_handles_ = false;

 public:
  void allow_handle_cuts(bool may) { may_cut_handles_ = may; }
  TriangleIndex index_;
};

}  // namespace

DiskExcisionStats excise_crossing_disks(TriangleSoup& mesh, std::vector<char>& on_cap,
                                        const std::vector<std::vector<std::pair<int, int>>>& places,
                                        int max_rings, bool may_cut_handles) {
  if (on_cap.size() != mesh.positions.size())
    throw std::logic_error("excise_crossing_disks: one cap flag per vertex");
  DiskExcisionStats s;
  if (places.empty()) return s;
  DiskCutter cutter(mesh, on_cap);
  cutter.allow_handle_cuts(may_cut_handles);
  const auto try_rings = [&](const std::vector<std::pair<int, int>>& place) {
    Refusal why = Refusal::gone;
    for (int rings = 0; rings <= max_rings && why != Refusal::none; ++rings)
      why = cutter.cut(place, rings, s);
    return why;
  };
  for (const auto& place : places) {
    if (!cutter.any_alive(place)) continue;
    ++s.places;
    const Refusal why = try_rings(place);
    s.cut += why == Refusal::none;
    s.too_large += why == Refusal::too_large;
    s.at_hole += why == Refusal::at_hole;
    s.rim_not_simple += why == Refusal::rim_not_simple;
    s.not_disks += why == Refusal::not_disks;
    s.no_patch += why == Refusal::no_patch;
    s.crossing += why == Refusal::crossing;
  }
  // A place whose cut is no disk (a ring of crossings around a tube) may still lose some of
  // its pairs, each cut on its own (a disk).
  cutter.allow_handle_cuts(false);
  for (const auto& place : places)
    for (const auto& pair : place)
      if (cutter.any_alive({pair})) s.pairs_cut_alone += try_rings({pair}) == Refusal::none;
  cutter.finish();
  return s;
}

}  // namespace refine
