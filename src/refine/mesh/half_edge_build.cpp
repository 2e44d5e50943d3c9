#include "refine/mesh/half_edge_build.h"

#include <algorithm>
#include <utility>

namespace refine {
namespace {

// The undirected edge of each triangle side (triangle f's side from corner i: slot 3f + i),
// numbered by their smaller then larger vertex: sides with one number are one edge.
std::vector<int> edge_numbers(std::size_t vertices, const std::vector<Triangle>& triangles,
                              std::size_t count) {
  const std::size_t slots = 3 * count;
  std::vector<int> first(vertices + 1, 0);
  auto ends = [&](std::size_t s) {
    const Triangle& t = triangles[s / 3];
    const int a = t[s % 3], b = t[(s % 3 + 1) % 3];
    return std::pair<int, int>{std::min(a, b), std::max(a, b)};
  };
  for (std::size_t s = 0; s < slots; ++s) ++first[ends(s).first + 1];
  for (std::size_t v = 0; v < vertices; ++v) first[v + 1] += first[v];
  std::vector<std::pair<int, int>> by_low(slots);  // (larger vertex, slot), bucketed by smaller
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (std::size_t s = 0; s < slots; ++s) {
    const auto [lo, hi] = ends(s);
    by_low[fill[lo]++] = {hi, static_cast<int>(s)};
  }
  std::vector<int> number(slots);
  int next = 0;
  for (std::size_t v = 0; v < vertices; ++v) {
    const auto begin = by_low.begin() + first[v], end = by_low.begin() + first[v + 1];
    std::sort(begin, end);
    for (auto it = begin; it != end; ++it) {
      if (it == begin || it->first != (it - 1)->first) ++next;
      number[it->second] = next - 1;
    }
  }
  return number;
}

// add_face() for one triangle, step for step (OpenMesh 9.0, PolyConnectivity.cc), on the
// arrays.
class Builder {
 public:
  Builder(std::size_t vertices, std::size_t triangles, std::vector<int> edge_number,
          HalfEdgeArrays& out)
      : m_(out), edge_number_(std::move(edge_number)) {
    m_ = HalfEdgeArrays{};
    m_.vertex_halfedge.assign(vertices, -1);
    m_.face_halfedge.reserve(triangles);
    for (auto* a : {&m_.to_vertex, &m_.next, &m_.prev, &m_.face})
      a->reserve(2 * vertices + 2 * triangles);
    edge_of_number_.assign(edge_number_.size(), -1);
  }

  bool add(std::size_t f, const Triangle& v) {
    if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) return false;
    struct Side {
      int halfedge;
      bool is_new, needs_adjust;
    } side[3];
    std::pair<int, int> next_cache[18];
    int cached = 0;
    for (int i = 0; i < 3; ++i) {
      const int ii = (i + 1) % 3;
      if (!vertex_is_boundary(v[i])) return false;  // a complex vertex
      side[i] = {find_halfedge(3 * f + i, v[ii]), false, false};
      side[i].is_new = side[i].halfedge < 0;
      if (!side[i].is_new && !is_boundary(side[i].halfedge)) return false;  // a complex edge
    }
    // Relinks the fans around a corner whose two sides exist but do not follow each other.
    for (int i = 0; i < 3; ++i) {
      const int ii = (i + 1) % 3;
      if (side[i].is_new || side[ii].is_new) continue;
      const int inner_prev = side[i].halfedge, inner_next = side[ii].halfedge;
      if (m_.next[inner_prev] == inner_next) continue;
      int boundary_prev = opposite(inner_next);
      do boundary_prev = opposite(m_.next[boundary_prev]);
      while (!is_boundary(boundary_prev));
      const int boundary_next = m_.next[boundary_prev];
      if (boundary_prev == inner_prev) return false;  // the relinking fails
      next_cache[cached++] = {boundary_prev, m_.next[inner_prev]};
      next_cache[cached++] = {m_.prev[inner_next], boundary_next};
      next_cache[cached++] = {inner_prev, inner_next};
    }
    for (int i = 0; i < 3; ++i)
      if (side[i].is_new) side[i].halfedge = new_edge(3 * f + i, v[i], v[(i + 1) % 3]);
    const int fh = static_cast<int>(m_.face_halfedge.size());
    m_.face_halfedge.push_back(side[2].halfedge);
    for (int i = 0; i < 3; ++i) {
      const int ii = (i + 1) % 3, vh = v[ii];
      const int inner_prev = side[i].halfedge, inner_next = side[ii].halfedge;
      const int id = (side[i].is_new ? 1 : 0) | (side[ii].is_new ? 2 : 0);
      if (id) {
        const int outer_prev = opposite(inner_next), outer_next = opposite(inner_prev);
        if (id == 1) {
          next_cache[cached++] = {m_.prev[inner_next], outer_next};
          m_.vertex_halfedge[vh] = outer_next;
        } else if (id == 2) {
          const int boundary_next = m_.next[inner_prev];
          next_cache[cached++] = {outer_prev, boundary_next};
          m_.vertex_halfedge[vh] = boundary_next;
        } else if (m_.vertex_halfedge[vh] < 0) {
          m_.vertex_halfedge[vh] = outer_next;
          next_cache[cached++] = {outer_prev, outer_next};
        } else {
          const int boundary_next = m_.vertex_halfedge[vh];
          next_cache[cached++] = {m_.prev[boundary_next], outer_next};
          next_cache[cached++] = {outer_prev, boundary_next};
        }
        next_cache[cached++] = {inner_prev, inner_next};
      } else {
        side[ii].needs_adjust = m_.vertex_halfedge[vh] == inner_next;
      }
      m_.face[inner_prev] = fh;
    }
    for (int i = 0; i < cached; ++i) {
      m_.next[next_cache[i].first] = next_cache[i].second;
      m_.prev[next_cache[i].second] = next_cache[i].first;
    }
    for (int i = 0; i < 3; ++i)
      if (side[i].needs_adjust) adjust_outgoing_halfedge(v[i]);
    return true;
  }

 private:
  static int opposite(int h) { return h ^ 1; }
  bool is_boundary(int h) const { return m_.face[h] < 0; }
  bool vertex_is_boundary(int v) const {
    const int h = m_.vertex_halfedge[v];
    return h < 0 || is_boundary(h);
  }
  // The halfedge of side `slot` (its start's to `to`): its edge's, in its direction.
  int find_halfedge(std::size_t slot, int to) const {
    const int e = edge_of_number_[edge_number_[slot]];
    if (e < 0) return -1;
    return m_.to_vertex[2 * e] == to ? 2 * e : 2 * e + 1;
  }
  int new_edge(std::size_t slot, int from, int to) {
    const int e = static_cast<int>(m_.edges());
    edge_of_number_[edge_number_[slot]] = e;
    for (const int end : {to, from}) {
      m_.to_vertex.push_back(end);
      m_.next.push_back(-1);
      m_.prev.push_back(-1);
      m_.face.push_back(-1);
    }
    return 2 * e;
  }
  // The first boundary halfedge out of v, clockwise from its current one.
  void adjust_outgoing_halfedge(int v) {
    const int start = m_.vertex_halfedge[v];
    int h = start;
    while (h >= 0) {
      if (is_boundary(h)) {
        m_.vertex_halfedge[v] = h;
        return;
      }
      h = m_.next[opposite(h)];
      if (h == start) return;
    }
  }

  HalfEdgeArrays& m_;
  std::vector<int> edge_number_;     // per triangle side
  std::vector<int> edge_of_number_;  // -1 until made
};

}  // namespace

int build_half_edges(std::size_t vertices, const std::vector<Triangle>& triangles,
                     std::size_t count, HalfEdgeArrays& out) {
  Builder builder(vertices, count, edge_numbers(vertices, triangles, count), out);
  for (std::size_t f = 0; f < count; ++f)
    if (!builder.add(f, triangles[f])) return static_cast<int>(f);
  return -1;
}

}  // namespace refine
