#pragma once
// The winding number of a closed, consistently oriented surface around points, by the signed
// crossings of a ray: the triangles that cover the point's projection along the ray, above it,
// each counted +1 where it faces along the ray and -1 where against (1 inside an outward
// surface, 0 outside). A grid over the projection finds them, so a query costs the triangles
// over one cell instead of all of them (the repair's nesting test summed every triangle's solid
// angle per point: 40 s for a Slicer brain surface of 580k triangles and 500 specks in it).
// The ray runs along a fixed oblique direction, so that the grid-aligned vertices of
// marching-cubes surfaces do not put points on projected edges; a point exactly on one may
// count wrongly (callers vote over several points).
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

class WindingIndex {
 public:
  // `faces`: indices into mesh.triangles; the mesh must outlive the index.
  WindingIndex(const TriangleSoup& mesh, const std::vector<int>& faces);
  int winding_number(const Vec3& p) const;

 private:
  struct Projected {
    double u[3], v[3], w[3];
    int sign;  // +1 where the triangle faces along the ray
  };
  int cell_of(double u, double v, int& i, int& j) const;

  std::vector<Projected> triangles_;
  std::vector<int> cell_start_, cell_triangles_;  // CSR: the triangles over each cell
  double u0_ = 0, v0_ = 0, cell_ = 1;
  int nu_ = 0, nv_ = 0;
};

}  // namespace refine
