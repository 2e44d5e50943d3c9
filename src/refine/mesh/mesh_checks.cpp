#include "refine/mesh/mesh_checks.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/topology.h"

namespace refine {
namespace {

std::string tri_name(std::size_t f, const Triangle& t) {
  std::ostringstream s;
  s << "triangle " << f << " (" << t[0] << ", " << t[1] << ", " << t[2] << ")";
  return s.str();
}

int root_of(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

void validate_mesh(const TriangleSoup& mesh, const std::string& source) {
  const int n = static_cast<int>(mesh.positions.size());
  if (mesh.triangles.size() < 4) throw InvalidInput(source + ": fewer than 4 triangles");
  for (int v = 0; v < n; ++v)
    if (!is_finite(mesh.positions[v]) || std::abs(mesh.positions[v].x) > 1e12 ||
        std::abs(mesh.positions[v].y) > 1e12 || std::abs(mesh.positions[v].z) > 1e12)
      throw InvalidInput(source + ": vertex " + std::to_string(v) +
                         " is not finite or beyond 1e12 mm");
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    for (int c : t)
      if (c < 0 || c >= n) throw InvalidInput(source + ": " + tri_name(f, t) + " has a bad index");
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      throw InvalidInput(source + ": " + tri_name(f, t) + " repeats a vertex");
    const Vec3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const double area2 = norm(cross(b - a, c - a));
    const double longest2 = std::max({sqrnorm(b - a), sqrnorm(c - b), sqrnorm(a - c)});
    if (!(area2 > 1e-12 * longest2))
      throw InvalidInput(source + ": " + tri_name(f, t) + " is degenerate (zero area)");
  }
  const VertexTriangles of_vertex(mesh.triangles, static_cast<std::size_t>(n));
  const std::vector<int>& first = of_vertex.first;
  const std::vector<int>& around = of_vertex.around;
  // Duplicates meet at their smallest corner: per vertex, its triangles' other two corners
  // sorted, then by triangle. The first duplicate reported is the one of the smallest corners,
  // as a sort of every triangle's sorted corners would find it, without that 5M-key sort.
  std::vector<std::pair<std::array<int, 2>, int>> others_of;
  for (int v = 0; v < n; ++v) {
    others_of.clear();
    for (int i = first[v]; i < first[v + 1]; ++i) {
      std::array<int, 3> key = mesh.triangles[around[i]];
      std::sort(key.begin(), key.end());
      if (key[0] == v) others_of.push_back({{key[1], key[2]}, around[i]});
    }
    std::sort(others_of.begin(), others_of.end());
    for (std::size_t i = 1; i < others_of.size(); ++i)
      if (others_of[i].first == others_of[i - 1].first) {
        const int f = others_of[i].second;
        throw InvalidInput(source + ": " + tri_name(f, mesh.triangles[f]) +
                           " duplicates triangle " + std::to_string(others_of[i - 1].second));
      }
  }
  // Each directed edge may occur once: twice means two triangles disagree on orientation
  // (or a non-manifold edge). Then no undirected edge is on three or more triangles either:
  // three would repeat one of its two directions.
  // Per vertex, the edges out of it by their other end, then triangle: the first repeat is
  // the smallest repeated edge, as a sort of every directed edge would find it.
  std::vector<std::pair<int, int>> out;
  for (int v = 0; v < n; ++v) {
    out.clear();
    for (int i = first[v]; i < first[v + 1]; ++i) {
      const Triangle& t = mesh.triangles[around[i]];
      const int c = corner_of(t, v);
      out.push_back({t[(c + 1) % 3], around[i]});
    }
    std::sort(out.begin(), out.end());
    for (std::size_t i = 1; i < out.size(); ++i)
      if (out[i].first == out[i - 1].first) {
        const int f = out[i].second;
        std::ostringstream m;
        m << source << ": edge (" << v << ", " << out[i].first << ") of "
          << tri_name(f, mesh.triangles[f]) << " runs the same way in triangle "
          << out[i - 1].second << " (inconsistent orientation or non-manifold edge)";
        throw InvalidInput(m.str());
      }
  }
  // A vertex is manifold when the opposite edges of its triangles form one connected fan, each
  // fan's vertices numbered by a sorted list.
  std::vector<std::array<int, 2>> opposite;
  std::vector<int> fan, parent;
  for (int v = 0; v < n; ++v) {
    if (first[v] == first[v + 1]) continue;
    opposite.clear();
    fan.clear();
    for (int i = first[v]; i < first[v + 1]; ++i) {
      const Triangle& t = mesh.triangles[around[i]];
      std::array<int, 2> others{};
      int k = 0;
      for (int c : t)
        if (c != v) others[k++] = c;
      opposite.push_back(others);
      fan.insert(fan.end(), others.begin(), others.end());
    }
    std::sort(fan.begin(), fan.end());
    fan.erase(std::unique(fan.begin(), fan.end()), fan.end());
    const auto id = [&](int w) {
      return static_cast<int>(std::lower_bound(fan.begin(), fan.end(), w) - fan.begin());
    };
    parent.resize(fan.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (const auto& [a, b] : opposite) parent[root_of(parent, id(a))] = root_of(parent, id(b));
    int roots = 0;
    for (int i = 0; i < static_cast<int>(parent.size()); ++i) roots += root_of(parent, i) == i;
    if (roots != 1)
      throw InvalidInput(source + ": vertex " + std::to_string(v) + " joins " +
                         std::to_string(roots) +
                         " separate fans of triangles (non-manifold vertex)");
  }
}

int remove_unreferenced_vertices(TriangleSoup& mesh) {
  std::vector<int> remap(mesh.positions.size(), -1);
  for (const auto& t : mesh.triangles)
    for (int c : t)
      if (c >= 0 && c < static_cast<int>(remap.size())) remap[c] = 0;
  const int dropped = static_cast<int>(std::count(remap.begin(), remap.end(), -1));
  if (dropped == 0) return 0;
  int next = 0;
  std::vector<Vec3> kept;
  kept.reserve(remap.size() - static_cast<std::size_t>(dropped));
  for (std::size_t v = 0; v < remap.size(); ++v)
    if (remap[v] == 0) {
      remap[v] = next++;
      kept.push_back(mesh.positions[v]);
    }
  for (auto& t : mesh.triangles)
    for (int& c : t) c = remap[c];
  mesh.positions = std::move(kept);
  return dropped;
}

void validate_mesh(const Mesh& mesh, const std::string& source) {
  validate_mesh(mesh.to_soup(), source);
}

int check_mesh_inside_volume(const std::vector<Vec3>& positions, const Volume& volume,
                             double capture_mm, const std::string& source) {
  int inside = 0, beyond = 0;
  const Vec3 spacing = volume.spacing();
  for (const Vec3& p : positions) {
    const Vec3 idx = volume.world_to_index(p);
    if (volume.contains_index(idx)) {
      ++inside;
      continue;
    }
    // Distance (mm) outside the grid, per axis in the grid's own frame.
    Vec3 out;
    for (int a = 0; a < 3; ++a) {
      const double below = -idx[a], above = idx[a] - (volume.size()[a] - 1);
      out[a] = std::max({0.0, below, above}) * spacing[a];
    }
    beyond += norm(out) > capture_mm;
  }
  if (inside == 0 && !positions.empty()) {
    const Vec3& p = positions[0];
    const Vec3 idx = volume.world_to_index(p);
    std::ostringstream m;
    m << source << ": no vertex lies inside the volume (vertex 0 at (" << p.x << ", " << p.y << ", "
      << p.z << ") mm, continuous index " << idx.x << ", " << idx.y << ", " << idx.z
      << "); is the mesh in the volume's world (LPS) coordinates?";
    throw InvalidInput(m.str());
  }
  return beyond;
}

std::vector<Vec3> triangle_normals(const Mesh& mesh) {
  std::vector<Vec3> normals;
  normals.reserve(mesh.n_faces());
  for (const FaceHandle f : mesh.faces()) {
    const Triangle t = mesh.triangle(f);
    normals.push_back(normalized(cross(mesh.position(t[1]) - mesh.position(t[0]),
                                       mesh.position(t[2]) - mesh.position(t[0]))));
  }
  return normals;
}

std::vector<Vec3> vertex_normals(const Mesh& mesh) {
  return vertex_normals(mesh, mesh.points());
}

std::vector<Vec3> vertex_normals(const Mesh& mesh, const Vec3* at) {
  return vertex_normals(mesh.triangles(), at, mesh.n_vertices());
}

std::vector<Vec3> vertex_normals(const TriangleSoup& soup) {
  return vertex_normals(soup.triangles, soup.positions.data(), soup.positions.size());
}

std::vector<Vec3> vertex_normals(const std::vector<Triangle>& triangles, const Vec3* at,
                                 std::size_t vertices) {
  std::vector<Vec3> normal(vertices);
  for (const Triangle& t : triangles) {
    const Vec3 area2 = cross(at[t[1]] - at[t[0]], at[t[2]] - at[t[0]]);
    for (int v : t) normal[v] += area2;
  }
  for (Vec3& n : normal) n = norm(n) > 0 ? normalized(n) : Vec3{};
  return normal;
}

std::vector<char> folded_triangles(const Mesh& mesh, const std::vector<Vec3>& normals) {
  std::vector<char> folded(mesh.n_faces(), 0);
  for (const FaceHandle f : mesh.faces()) {
    // The edges in the corners' order (Mesh::triangle): t0->t1, t1->t2, t2->t0.
    const HalfedgeHandle last = mesh.halfedge_handle(f);
    const HalfedgeHandle first = mesh.next_halfedge_handle(last);
    Vec3 around;
    for (const HalfedgeHandle h : {first, mesh.next_halfedge_handle(first), last}) {
      const FaceHandle g = mesh.opposite_face_handle(h);
      if (g.is_valid()) around += normals[g.idx()];
    }
    folded[f.idx()] = dot(normals[f.idx()], around) < 0;
  }
  return folded;
}

int count_inverted_triangles(const Mesh& mesh, const std::vector<Vec3>& normals_before,
                             const std::vector<char>& folded_before) {
  const auto now = triangle_normals(mesh);
  int inverted = 0;
  for (std::size_t f = 0; f < now.size() && f < normals_before.size(); ++f)
    if (!folded_before[f] && dot(now[f], normals_before[f]) < 0) ++inverted;
  return inverted;
}

}  // namespace refine
