#pragma once
// OpenMesh's half-edge structure for the operators that change connectivity (ES, remeshing).
// Included only by their translation units: everything else exchanges refine::Mesh.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <string>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"

namespace refine::halfedge {

struct DoubleTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
};
using HalfEdgeMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

inline Vec3 to_vec(const OpenMesh::Vec3d& p) {
  return {p[0], p[1], p[2]};
}
inline OpenMesh::Vec3d to_point(const Vec3& p) {
  return {p.x, p.y, p.z};
}

// Vertex i of `mesh` becomes vertex handle i. Throws InvalidInput naming `who` if OpenMesh
// refuses a face (the mesh is not a manifold triangle mesh).
inline HalfEdgeMesh build(const Mesh& mesh, const std::string& who) {
  // OpenMesh reports refused faces and collapses on its own streams; we act on its return
  // values and report through ours.
  static const bool silenced = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)silenced;
  HalfEdgeMesh m;
  std::vector<HalfEdgeMesh::VertexHandle> vh;
  vh.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) vh.push_back(m.add_vertex(to_point(p)));
  for (const auto& t : mesh.triangles)
    if (!m.add_face(vh[t[0]], vh[t[1]], vh[t[2]]).is_valid())
      throw InvalidInput(who + ": the mesh is not a manifold triangle mesh");
  return m;
}

// Positions and triangles back from `m` (after garbage collection, if anything was deleted).
inline void extract(const HalfEdgeMesh& m, Mesh& mesh) {
  mesh.positions.clear();
  mesh.positions.reserve(m.n_vertices());
  for (auto v : m.vertices()) mesh.positions.push_back(to_vec(m.point(v)));
  mesh.triangles.clear();
  mesh.triangles.reserve(m.n_faces());
  for (auto f : m.faces()) {
    Triangle t{};
    int k = 0;
    for (auto v : m.fv_range(f)) t[k++] = v.idx();
    mesh.triangles.push_back(t);
  }
}

}  // namespace refine::halfedge
