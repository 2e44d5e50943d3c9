#pragma once
// The triangles of a mesh while its connectivity changes (edge swaps, collapses, hole
// patches): would a new triangle cross any of them? Triangles are binned by the cells their
// surface passes through (cell_raster.h), and the triangles around a vertex of high valence
// (a hub) are a group, as in the static grids of surface_grid.h: a query passes over a group
// in a cell at once where each of its new triangles has the hub as a corner, and finds those
// pairs where the edge of one opposite the hub meets the other. Binned by boxes, each edge swap
// at a fan pole of valence N met the pole's N needles (a quadratic ES).
#include <memory>
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

// Vertices and faces keep their numbers (OpenMesh handles before garbage collection); a face
// whose corners change is re-registered with replace().
class TriangleIndex {
 public:
  TriangleIndex(std::vector<Vec3> positions, std::vector<Triangle> triangles);
  ~TriangleIndex();
  TriangleIndex(const TriangleIndex&) = delete;
  TriangleIndex& operator=(const TriangleIndex&) = delete;

  // Does `t` cross an indexed triangle other than the faces in `skip`? Queries mark the faces
  // they test (a face is tested once a pass): not for concurrent use, even through a const
  // reference.
  bool crosses_any(const Triangle& t, const std::vector<int>& skip) const;
  // Does any of `ts` cross an indexed triangle (other than `skip`) or another of `ts`?
  bool crosses_any(const std::vector<Triangle>& ts, const std::vector<int>& skip) const;
  void replace(int face, const Triangle& t);
  void remove(int face);
  // Moves a vertex (or adds one beyond the last); the caller replaces (or skips) every face
  // that uses it.
  void move_vertex(int v, const Vec3& p) {
    if (v >= static_cast<int>(positions_.size())) positions_.resize(v + 1);
    positions_[v] = p;
  }
  const Vec3& position(int v) const { return positions_[v]; }

 private:
  struct Cells;
  std::vector<Vec3> positions_;
  std::vector<Triangle> triangles_;
  std::unique_ptr<Cells> cells_;
};

}  // namespace refine
