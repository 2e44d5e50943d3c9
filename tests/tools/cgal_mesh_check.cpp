// cgal-mesh-check: an independent look at a triangle mesh file, with CGAL instead of
// refine-mesh's own code (issue 11, the real-scan test bench). Prints one JSON line:
//
//   vertices, triangles (as read: CGAL::IO::read_polygon_soup, nothing repaired),
//   polygon_mesh        CGAL::Polygon_mesh_processing::is_polygon_soup_a_polygon_mesh as read
//                       (no orient_polygon_soup, no merging of duplicate points),
//   non_triangles       polygons with other than 3 corners (they are skipped below),
//   unused_vertices, duplicate_points (coordinates equal to an earlier point's),
//   degenerate_triangles (collinear corners or a repeated index),
//   non_manifold_edges  edges used by more than two triangles,
//   non_manifold_vertices vertices whose triangles form more than one fan (across edges used
//                       by at most two triangles),
//   inconsistent_edges  edges used by exactly two triangles in the same direction,
//   boundary_edges, boundary_loops (components of the boundary-edge graph),
//   closed              no boundary edge and no non-manifold edge,
//   components          connected through shared vertex indices,
//   euler, genus        chi = V - E + F over the used vertices; genus = (2C - chi - loops) / 2
//                       (meaningful only when polygon_mesh is true),
//   self_intersections  pairs of intersecting triangles. When the soup is a polygon mesh:
//                       PMP::self_intersections<CGAL::Sequential_tag> on a Surface_mesh
//                       (degenerate faces count as a pair (f, f), as CGAL reports them);
//                       otherwise the same predicates (CGAL 5.5's do_faces_intersect: shared
//                       edge -> coplanar overlap, shared vertex -> opposite segments, else
//                       triangle-triangle) run on the soup by vertex index.
//   self_intersections_method "pmp" or "soup"; soup_self_intersections is always given (on a
//                       polygon mesh it must equal the PMP count: a check of this tool).
//
// Usage: cgal-mesh-check MESH [--no-self-intersections]
// Exit 0 when it ran (whatever it found), 2 when the file cannot be read, 1 on usage errors.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Triangle = std::array<std::size_t, 3>;
namespace PMP = CGAL::Polygon_mesh_processing;

struct UnionFind {
  std::vector<std::size_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::size_t a, std::size_t b) { parent[find(a)] = find(b); }
};

using Edge = std::pair<std::size_t, std::size_t>;
Edge undirected(std::size_t a, std::size_t b) {
  return a < b ? Edge{a, b} : Edge{b, a};
}

bool degenerate(const std::vector<Point>& p, const Triangle& t) {
  return t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || CGAL::collinear(p[t[0]], p[t[1]], p[t[2]]);
}

// CGAL 5.5's do_faces_intersect (Polygon_mesh_processing/self_intersections.h), on vertex
// indices instead of halfedges.
bool soup_faces_intersect(const std::vector<Point>& p, const Triangle& a, const Triangle& b) {
  int shared = 0, ia = -1, ib = -1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        ++shared;
        if (ia < 0) ia = i, ib = j;
      }
  if (shared >= 2) {
    // The shared edge (u, v) and the third corners c of a, d of b.
    std::size_t c = 0, d = 0;
    for (int i = 0; i < 3; ++i)
      if (std::find(b.begin(), b.end(), a[i]) == b.end()) c = a[i];
    for (int j = 0; j < 3; ++j)
      if (std::find(a.begin(), a.end(), b[j]) == a.end()) d = b[j];
    if (shared == 3) return true;  // the same triangle twice
    std::size_t u = 0, v = 0;
    bool first = true;
    for (int i = 0; i < 3; ++i)
      if (a[i] != c) (first ? u : v) = a[i], first = false;
    return CGAL::coplanar(p[u], p[v], p[c], p[d]) &&
           CGAL::coplanar_orientation(p[u], p[v], p[c], p[d]) == CGAL::POSITIVE;
  }
  if (shared == 1) {
    const Kernel::Triangle_3 ta(p[a[0]], p[a[1]], p[a[2]]), tb(p[b[0]], p[b[1]], p[b[2]]);
    const Kernel::Segment_3 sa(p[a[(ia + 1) % 3]], p[a[(ia + 2) % 3]]);
    const Kernel::Segment_3 sb(p[b[(ib + 1) % 3]], p[b[(ib + 2) % 3]]);
    return CGAL::do_intersect(ta, sb) || CGAL::do_intersect(tb, sa);
  }
  return CGAL::do_intersect(Kernel::Triangle_3(p[a[0]], p[a[1]], p[a[2]]),
                            Kernel::Triangle_3(p[b[0]], p[b[1]], p[b[2]]));
}

std::size_t soup_self_intersections(const std::vector<Point>& points,
                                    const std::vector<Triangle>& tris) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t>;
  std::vector<Box> boxes;
  std::size_t count = 0;
  for (std::size_t f = 0; f < tris.size(); ++f) {
    const Triangle& t = tris[f];
    if (degenerate(points, t)) {
      ++count;  // reported as (f, f), like PMP::self_intersections
      continue;
    }
    boxes.emplace_back(points[t[0]].bbox() + points[t[1]].bbox() + points[t[2]].bbox(), f);
  }
  CGAL::box_self_intersection_d<CGAL::Sequential_tag>(
      boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
        if (soup_faces_intersect(points, tris[a.info()], tris[b.info()])) ++count;
      });
  return count;
}

std::string json_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  bool self_intersections = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-self-intersections")
      self_intersections = false;
    else if (a == "-h" || a == "--help") {
      std::cout << "usage: cgal-mesh-check MESH(.off|.ply|.obj|.stl) [--no-self-intersections]\n";
      return 0;
    } else if (path.empty())
      path = a;
    else {
      std::cerr << "cgal-mesh-check: unexpected argument " << a << "\n";
      return 1;
    }
  }
  if (path.empty()) {
    std::cerr << "usage: cgal-mesh-check MESH [--no-self-intersections]\n";
    return 1;
  }

  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  if (!CGAL::IO::read_polygon_soup(path, points, polygons)) {
    std::cerr << "cgal-mesh-check: " << path << ": CGAL cannot read it\n";
    return 2;
  }
  const bool polygon_mesh = PMP::is_polygon_soup_a_polygon_mesh(polygons);

  std::vector<Triangle> tris;
  std::size_t non_triangles = 0, bad_index = 0;
  for (const auto& poly : polygons) {
    if (poly.size() != 3) {
      ++non_triangles;
      continue;
    }
    if (poly[0] >= points.size() || poly[1] >= points.size() || poly[2] >= points.size()) {
      ++bad_index;
      continue;
    }
    tris.push_back({poly[0], poly[1], poly[2]});
  }

  // Points: used, duplicated coordinates.
  std::vector<char> used(points.size(), 0);
  for (const auto& t : tris)
    for (auto v : t) used[v] = 1;
  const std::size_t used_count = std::count(used.begin(), used.end(), 1);
  std::size_t duplicates = 0;
  {
    std::vector<std::size_t> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return points[a] < points[b]; });
    for (std::size_t i = 1; i < order.size(); ++i)
      if (points[order[i]] == points[order[i - 1]]) ++duplicates;
  }

  // Edges: how many triangles use each, and in which directions.
  struct EdgeUse {
    int count = 0, forward = 0;  // forward: traversed from the smaller index to the larger
  };
  std::map<Edge, EdgeUse> edges;
  std::size_t degenerate_count = 0;
  for (const auto& t : tris) {
    if (degenerate(points, t)) ++degenerate_count;
    for (int i = 0; i < 3; ++i) {
      const std::size_t a = t[i], b = t[(i + 1) % 3];
      if (a == b) continue;
      EdgeUse& e = edges[undirected(a, b)];
      ++e.count;
      if (a < b) ++e.forward;
    }
  }
  std::size_t non_manifold_edges = 0, boundary_edges = 0, inconsistent = 0;
  UnionFind boundary_graph(points.size());
  std::vector<char> on_boundary(points.size(), 0);
  for (const auto& [e, use] : edges) {
    if (use.count > 2) ++non_manifold_edges;
    if (use.count == 1) {
      ++boundary_edges;
      boundary_graph.unite(e.first, e.second);
      on_boundary[e.first] = on_boundary[e.second] = 1;
    }
    if (use.count == 2 && use.forward != 1) ++inconsistent;
  }
  std::size_t boundary_loops = 0;
  for (std::size_t v = 0; v < points.size(); ++v)
    if (on_boundary[v] && boundary_graph.find(v) == v) ++boundary_loops;

  // Vertex fans: the triangles around a vertex, joined across edges used by at most two.
  std::vector<std::vector<std::size_t>> vertex_faces(points.size());
  for (std::size_t f = 0; f < tris.size(); ++f)
    for (auto v : tris[f])
      if (vertex_faces[v].empty() || vertex_faces[v].back() != f) vertex_faces[v].push_back(f);
  std::size_t non_manifold_vertices = 0;
  for (std::size_t v = 0; v < points.size(); ++v) {
    const auto& faces = vertex_faces[v];
    if (faces.size() < 2) continue;
    std::map<std::size_t, std::vector<std::size_t>> by_other;  // other end of an edge at v
    for (std::size_t k = 0; k < faces.size(); ++k)
      for (auto w : tris[faces[k]])
        if (w != v) by_other[w].push_back(k);
    UnionFind fans(faces.size());
    for (const auto& [w, ks] : by_other) {
      const auto it = edges.find(undirected(v, w));
      if (it == edges.end() || it->second.count > 2) continue;
      for (std::size_t k = 1; k < ks.size(); ++k) fans.unite(ks[0], ks[k]);
    }
    std::size_t n_fans = 0;
    for (std::size_t k = 0; k < faces.size(); ++k)
      if (fans.find(k) == k) ++n_fans;
    if (n_fans > 1) ++non_manifold_vertices;
  }

  // Components through shared vertices; Euler characteristic and genus.
  UnionFind comp(points.size());
  for (const auto& t : tris) comp.unite(t[0], t[1]), comp.unite(t[1], t[2]);
  std::size_t components = 0;
  for (std::size_t v = 0; v < points.size(); ++v)
    if (used[v] && comp.find(v) == v) ++components;
  const long long euler = static_cast<long long>(used_count) -
                          static_cast<long long>(edges.size()) +
                          static_cast<long long>(tris.size());
  const long long twice_genus =
      2 * static_cast<long long>(components) - euler - static_cast<long long>(boundary_loops);

  // Self-intersections.
  long long pmp_count = -1, soup_count = -1;
  std::string method = "none";
  if (self_intersections) {
    soup_count = static_cast<long long>(soup_self_intersections(points, tris));
    method = "soup";
    if (polygon_mesh && non_triangles == 0 && bad_index == 0) {
      CGAL::Surface_mesh<Point> mesh;
      PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
      using Face = CGAL::Surface_mesh<Point>::Face_index;
      std::vector<std::pair<Face, Face>> pairs;
      PMP::self_intersections<CGAL::Sequential_tag>(mesh, std::back_inserter(pairs));
      pmp_count = static_cast<long long>(pairs.size());
      method = "pmp";
    }
  }

  std::printf(
      "{\"file\": \"%s\", \"vertices\": %zu, \"triangles\": %zu, \"polygon_mesh\": %s, "
      "\"non_triangles\": %zu, \"bad_indices\": %zu, \"unused_vertices\": %zu, "
      "\"duplicate_points\": %zu, \"degenerate_triangles\": %zu, \"non_manifold_edges\": %zu, "
      "\"non_manifold_vertices\": %zu, \"inconsistent_edges\": %zu, \"boundary_edges\": %zu, "
      "\"boundary_loops\": %zu, \"closed\": %s, \"manifold\": %s, \"components\": %zu, "
      "\"euler\": %lld, \"genus\": %s, \"self_intersections\": %lld, "
      "\"self_intersections_method\": \"%s\", \"soup_self_intersections\": %lld}\n",
      json_escape(path).c_str(), points.size(), tris.size(), polygon_mesh ? "true" : "false",
      non_triangles, bad_index, points.size() - used_count, duplicates, degenerate_count,
      non_manifold_edges, non_manifold_vertices, inconsistent, boundary_edges, boundary_loops,
      boundary_edges == 0 && non_manifold_edges == 0 ? "true" : "false",
      non_manifold_edges == 0 && non_manifold_vertices == 0 ? "true" : "false", components, euler,
      twice_genus % 2 == 0 ? std::to_string(twice_genus / 2).c_str()
                           : std::to_string(twice_genus / 2.0).c_str(),
      pmp_count >= 0 ? pmp_count : soup_count, method.c_str(), soup_count);
  return 0;
}
