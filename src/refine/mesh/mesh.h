#pragma once
// The one mesh of the pipeline, from the repaired input to the written output: OpenMesh's
// half-edge triangle mesh, its points our Vec3 (world millimetres, LPS), so that a point is
// read without conversion and the points form one contiguous array. The per-vertex state the
// operators share (travel since the last ED, the ED's status, the held-back flag, the fitted
// wall thickness) lives in OpenMesh properties, which follow split, collapse and garbage
// collection. A file as read is a TriangleSoup (triangle_soup.h): it may not be a manifold
// until the repair has made it one, and a half-edge structure cannot hold what is not.
#include <OpenMesh/Core/Utils/vector_traits.hh>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/edge_status.h"
#include "refine/mesh/triangle_soup.h"

namespace OpenMesh {
template <>
struct vector_traits<refine::Vec3> {
  using vector_type = refine::Vec3;
  using value_type = double;
  static const size_t size_ = 3;
  static size_t size() { return 3; }
};
}  // namespace OpenMesh

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace refine {

struct MeshTraits : OpenMesh::DefaultTraits {
  using Point = Vec3;
  using Normal = OpenMesh::Vec3d;
  // Deletion (collapse, garbage collection) needs the status bits.
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using MeshKernel = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;
using VertexHandle = OpenMesh::VertexHandle;
using FaceHandle = OpenMesh::FaceHandle;
using EdgeHandle = OpenMesh::EdgeHandle;
using HalfedgeHandle = OpenMesh::HalfedgeHandle;

// See Mesh::shape_remainder.
struct ShapeRemainder {
  double mm = std::numeric_limits<double>::quiet_NaN();
  double sigma = 0, curvature_sigma = 0;
  Vec3 at{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
          std::numeric_limits<double>::quiet_NaN()};
};

class Mesh : public MeshKernel {
 public:
  Mesh();

  // The half-edge mesh of a soup that is a consistently oriented 2-manifold: vertex i and
  // triangle f keep their numbers. Throws InvalidInput naming `source` where OpenMesh refuses
  // a triangle (validate_mesh names the exact fault; run it first on untrusted input).
  static Mesh from_soup(const TriangleSoup& soup, const std::string& source);
  // The same in place of this mesh's contents. A Mesh has no move (OpenMesh's property
  // containers declare only their copies), so `m = Mesh::from_soup(...)` copies the mesh whole:
  // a second at 5M triangles. On an exception the mesh is left part-built.
  void assign_soup(const TriangleSoup& soup, const std::string& source);
  TriangleSoup to_soup() const;

  std::size_t vertex_count() const { return n_vertices(); }
  std::size_t triangle_count() const { return n_faces(); }
  const Vec3& position(std::size_t v) const { return points()[v]; }
  void set_position(std::size_t v, const Vec3& p) { point(VertexHandle(static_cast<int>(v))) = p; }
  // All positions at once, e.g. to compare a step's start and end. A copy: const, so that
  // assigning to it (which would change nothing) does not compile.
  const std::vector<Vec3> positions() const { return {points(), points() + n_vertices()}; }
  // A triangle's corners, counter-clockwise seen from outside, in OpenMesh's face-vertex
  // order (from the soup, the soup's order).
  Triangle triangle(FaceHandle f) const {
    const HalfedgeHandle h = halfedge_handle(f);
    const HalfedgeHandle n = next_halfedge_handle(h);
    return {to_vertex_handle(h).idx(), to_vertex_handle(n).idx(), from_vertex_handle(h).idx()};
  }
  Triangle triangle(std::size_t f) const { return triangle(FaceHandle(static_cast<int>(f))); }
  // Every triangle's corners, indexed by face: for loops that visit each triangle many times.
  const std::vector<Triangle> triangles() const;

  // Per-vertex state shared by the operators.
  // Where the last ED put the vertex (NaN before any ED and after a remesh made or moved it):
  // the vertex is never farther from that edge point than from this position.
  Vec3& ed_position(VertexHandle v) { return property(ed_position_, v); }
  const Vec3& ed_position(VertexHandle v) const { return property(ed_position_, v); }
  double& travel_mm(VertexHandle v) { return property(travel_mm_, v); }
  double travel_mm(VertexHandle v) const { return property(travel_mm_, v); }
  // Where the last thin-wall probe (ED) found no wall behind the vertex; NaN where it found
  // one, where the last ED ended Outside or Flat or made no probes (paper mode, no wall fit),
  // and on a vertex no ED has seen. An ED that reuses it (edge_detector.cpp) keeps it.
  Vec3& wall_clear_at(VertexHandle v) { return property(wall_clear_at_, v); }
  const Vec3& wall_clear_at(VertexHandle v) const { return property(wall_clear_at_, v); }
  // The remainder of the curvature shift beyond first order (edge_detector_shape.cpp) the last
  // ED computed for the vertex, the scales it was computed at, and where the vertex was then
  // (NaN where none was): a later ED that places the vertex close by, at the same scales,
  // reuses it, the shape there being the same.
  ShapeRemainder& shape_remainder(VertexHandle v) { return property(shape_remainder_, v); }
  const ShapeRemainder& shape_remainder(VertexHandle v) const {
    return property(shape_remainder_, v);
  }
  double& wall_thickness_mm(VertexHandle v) { return property(wall_thickness_mm_, v); }
  double wall_thickness_mm(VertexHandle v) const { return property(wall_thickness_mm_, v); }
  EdgeStatus& edge_status(VertexHandle v) { return property(edge_status_, v); }
  EdgeStatus edge_status(VertexHandle v) const { return property(edge_status_, v); }
  // The last ED moved the vertex less than it found, so that no triangles cross.
  bool held_back(VertexHandle v) const { return property(held_back_, v) != 0; }
  void set_held_back(VertexHandle v, bool held) { property(held_back_, v) = held; }
  // The vertex is one of a cap that closes the mesh where the scan cuts the object
  // (hole_filling.h): no image edge supports it, so ED leaves it where it is. Kept through
  // reset_vertex_state; a split of an edge between two such vertices makes another.
  bool on_scan_cap(VertexHandle v) const { return property(on_scan_cap_, v) != 0; }
  void set_on_scan_cap(VertexHandle v, bool cap) { property(on_scan_cap_, v) = cap; }
  // Every vertex's on_scan_cap in vertex order, for the soup-level repairs, and set from one.
  std::vector<char> scan_cap_flags() const;
  void set_scan_cap_flags(const std::vector<char>& on_cap);
  // Gives a vertex made by an operator (a split) the state of one no ED has seen.
  void reset_vertex_state(VertexHandle v);
  // Per vertex, in vertex order: the wall thickness (NaN where none was fitted).
  std::vector<double> wall_thickness_per_vertex() const;

  // Handles cut so far (handle_cut.h), each genus - 1: the final topology check expects the
  // input's genus less these.
  int handles_cut() const { return handles_cut_; }
  void add_handles_cut(int n) { handles_cut_ += n; }

 private:
  OpenMesh::VPropHandleT<double> travel_mm_, wall_thickness_mm_;
  OpenMesh::VPropHandleT<Vec3> ed_position_, wall_clear_at_;
  OpenMesh::VPropHandleT<ShapeRemainder> shape_remainder_;
  OpenMesh::VPropHandleT<EdgeStatus> edge_status_;
  OpenMesh::VPropHandleT<char> held_back_;  // not bool: vector<bool> has no references
  OpenMesh::VPropHandleT<char> on_scan_cap_;
  int handles_cut_ = 0;
};

}  // namespace refine
