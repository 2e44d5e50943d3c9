#pragma once
// The winding number of a closed, consistently oriented surface around points, by the signed
// crossings of a ray: the triangles that cover the point's projection along the ray, above it,
// each counted +1 where it faces along the ray and -1 where against (1 inside an outward
// surface, 0 outside). A grid over the projection finds them, so a query costs the triangles
// over one cell instead of all of them (the repair's nesting test summed every triangle's solid
// angle per point: 40 s for a Slicer brain surface of 580k triangles and 500 specks in it).
// The default ray is oblique, so that the grid-aligned vertices of marching-cubes surfaces
// rarely put a point on a projected edge; on an edge it counts for one of the two triangles
// (each edge is evaluated in one order of its ends), on a projected vertex it may count wrongly
// (callers vote over several points).
#include <cstddef>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

class WindingIndex {
 public:
  static const Vec3 kObliqueRay;
  // `faces`: indices into mesh.triangles (copied: the index keeps what it needs).
  WindingIndex(const TriangleSoup& mesh, const std::vector<int>& faces,
               const Vec3& ray = kObliqueRay);
  int winding_number(const Vec3& p) const;

 private:
  struct Projected {
    double u[3], v[3], w[3];
    int sign;  // +1 where the triangle faces along the ray
  };
  void cell_of(double u, double v, int& i, int& j) const;

  Vec3 u_axis_, v_axis_, ray_;
  std::vector<Projected> triangles_;
  std::vector<std::size_t> cell_start_;  // the triangles over each cell, CSR
  std::vector<int> cell_triangles_;
  double u0_ = 0, v0_ = 0, cell_ = 1;
  int nu_ = 0, nv_ = 0;
};

}  // namespace refine
