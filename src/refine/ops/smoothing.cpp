#include "refine/ops/smoothing.h"

#include <algorithm>

#include "refine/core/parallel.h"
#include "refine/mesh/crossing_guard.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {

namespace {

// A cap where the scan cuts the object (Mesh::on_scan_cap) keeps to its plane of the scan's
// border: the move within the plane of the cap's own triangles around the vertex (those whose
// corners are all cap vertices), or none where they are not in one plane (a seam along an
// edge of the box) or there are none.
Vec3 in_cap_plane(const Mesh& mesh, VertexHandle v, const Vec3& move) {
  Vec3 plane;
  for (const FaceHandle f : mesh.vf_range(v)) {
    const Triangle t = mesh.triangle(f);
    if (!mesh.on_scan_cap(VertexHandle(t[0])) || !mesh.on_scan_cap(VertexHandle(t[1])) ||
        !mesh.on_scan_cap(VertexHandle(t[2])))
      continue;
    const Vec3 n = normalized(cross(mesh.position(t[1]) - mesh.position(t[0]),
                                    mesh.position(t[2]) - mesh.position(t[0])));
    if (sqrnorm(plane) == 0)
      plane = n;
    else if (dot(plane, n) < 1 - 1e-9)
      return {};
  }
  if (sqrnorm(plane) == 0) return {};
  return move - plane * dot(move, plane);
}

}  // namespace

std::vector<Vec3> smoothing_targets(const Mesh& mesh, const SmoothingParams& params) {
  const std::vector<Vec3> normal =
      params.kind == SmoothingKind::Tangential ? vertex_normals(mesh) : std::vector<Vec3>{};
  std::vector<Vec3> target(mesh.n_vertices());
  parallel_for(mesh.n_vertices(), params.threads, [&](std::size_t i) {
    const VertexHandle v(static_cast<int>(i));
    const Vec3& p = mesh.point(v);
    if (mesh.is_boundary(v)) {  // also an isolated vertex
      target[i] = p;
      return;
    }
    // The neighbours in index order: a fixed summation order, whatever the one-ring's start.
    thread_local std::vector<int> ring;
    ring.clear();
    for (const VertexHandle w : mesh.vv_range(v)) ring.push_back(w.idx());
    std::sort(ring.begin(), ring.end());
    Vec3 mean;
    for (int w : ring) mean += mesh.position(w);
    mean = mean / static_cast<double>(ring.size());
    target[i] = params.kind == SmoothingKind::Laplacian ? mean : p / 3.0 + mean * (2.0 / 3.0);
    if (mesh.on_scan_cap(v)) {
      target[i] = p + in_cap_plane(mesh, v, target[i] - p);
      return;
    }
    if (params.kind == SmoothingKind::Tangential) {
      const Vec3 move = target[i] - p;
      target[i] = p + move - normal[i] * dot(move, normal[i]);
    }
  });
  return target;
}

SmoothingStats smooth(Mesh& mesh, const SmoothingParams& params, std::vector<double>* travel,
                      const std::vector<Vec3>* targets) {
  const auto before = triangle_normals(mesh);
  const auto folded = folded_triangles(mesh, before);
  auto target = targets ? *targets : smoothing_targets(mesh, params);
  if (params.kind != SmoothingKind::Laplacian) {
    // The centroid region keeps a vertex from inverting its triangles while its neighbours
    // stand still; under simultaneous (Jacobi) moves on a curved, folded input a triangle can
    // still flip. Halve the moves of the corners of any triangle that would, until none does.
    for (int round = 0; round < 20; ++round) {
      bool any = false;
      for (std::size_t f = 0; f < mesh.n_faces(); ++f) {
        if (folded[f]) continue;
        const Triangle t = mesh.triangle(f);
        const Vec3 n = cross(target[t[1]] - target[t[0]], target[t[2]] - target[t[0]]);
        if (dot(n, before[f]) > 0) continue;
        any = true;
        for (int c : t) target[c] = (target[c] + mesh.position(c)) * 0.5;
      }
      if (!any) break;
    }
  }
  SmoothingStats s;
  if (params.prevent_crossings)
    s.held_back = hold_back_crossing_moves(mesh, target, params.threads).held_back;
  double sum = 0;
  for (std::size_t v = 0; v < target.size(); ++v) {
    const double d = norm(target[v] - mesh.position(v));
    sum += d;
    s.max_move_mm = std::max(s.max_move_mm, d);
    if (travel) (*travel)[v] += d;
    mesh.set_position(v, target[v]);
  }
  s.mean_move_mm = target.empty() ? 0 : sum / static_cast<double>(target.size());
  s.inverted = count_inverted_triangles(mesh, before, folded);
  return s;
}

}  // namespace refine
