#pragma once
// The image a closed mesh would give under a Gaussian blur: the gradient and Hessian of the
// blurred indicator L = G_Sigma * 1_V of the region V the mesh bounds, as surface integrals by
// the divergence theorem (grad L(x) = -oint G(x - y) n(y) dA, n pointing out of V). ED uses it
// to find where a blurred copy of its own result has its gradient maxima
// (edge_detector_shape.cpp).
#include <vector>

#include "refine/core/vec3.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

class BlurredMeshModel {
 public:
  // `away`: a vector per vertex pointing out of V (the dark side of a bright object); each
  // connected component takes the orientation most of its triangles agree with. The triangles
  // are integrated as curved patches through their corners, bent to the vertex normals (a flat
  // triangle of a convex mesh lies inside the surface and moves a blurred maximum inwards by
  // about a twelfth of curvature times edge length squared), with three points per patch, or
  // per sub-triangle where an edge is longer than `max_edge_mm` (at most 3 x 3). `cell_mm`: the
  // broad phase's cell size. `border`: per triangle, whether one of its edges has no second
  // triangle (empty: found from the triangles themselves).
  BlurredMeshModel(const std::vector<Triangle>& triangles, const std::vector<char>& border,
                   const std::vector<Vec3>& positions, const std::vector<Vec3>& away,
                   double cell_mm, double max_edge_mm);

  // The integration points within `radius` of p, in a fixed order, and whether any belongs to
  // a triangle on the mesh's border (the model is then not a closed region's).
  struct Support {
    std::vector<int> points;
    bool open = false;
  };
  // (An open support has no points: it stops at the first border point.)
  Support support(const Vec3& p, double radius) const;
  // Whether a point of a border or unplaced face lies within `radius` of p.
  bool open_within(const Vec3& p, double radius) const;

  struct Jet {
    Vec3 gradient;   // towards the inside of V
    Mat3 hessian{};  // hessian[a][b] = d gradient_b / d x_a
  };
  // At x, for the blur's inverse covariance, over a support; without the Gaussian's
  // normalisation (a factor common to all jets of one blur).
  Jet jet(const Vec3& x, const Mat3& inverse_covariance, const Support& s) const;

 private:
  struct Point {
    Vec3 at;
    Vec3 flux;  // weight times the patch's area element (normal out of V)
  };
  std::vector<Point> points_;
  std::vector<char> on_border_;
  Vec3 lo_;
  double cell_ = 1;
  int nx_ = 1, ny_ = 1, nz_ = 1;
  std::vector<int> cell_start_;  // the points of each cell: [cell_start_[c], cell_start_[c + 1])
  // Calls visit(point) for the points within `radius` of p, cell by cell, until it returns
  // false; whether it never did.
  template <class Visit>
  bool visit_within(const Vec3& p, double radius, Visit&& visit) const;
};

}  // namespace refine
