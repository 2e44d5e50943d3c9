#pragma once
// The triangles that may cross a query triangle: the registered triangles' surfaces in a grid
// (surface_grid.h), and those of the query's group by their directions from its hub
// (hub_directions.h). A pair in one group shares the hub, and crosses only on a ray from it
// that both span; a pair in no common group shares a cell.
#include "refine/mesh/hub_directions.h"
#include "refine/mesh/surface_grid.h"

namespace refine {

class CrossingBroadPhase {
 public:
  CrossingBroadPhase(const GridTriangles& set, double cell, int threads = 1)
      : surfaces_(set, cell, threads), directions_(set) {}
  // fn(g) for every registered face g that shares a cell with the query (its points, corners
  // and hub) or, in its group, a direction from the hub: at least once each (twice at most).
  template <class Fn>
  void candidates(const TrianglePoints& q, const Triangle& corners, int hub, Fn&& fn) const {
    surfaces_.near(q, hub, fn);
    if (hub >= 0) directions_.near(q, corners, hub, fn);
  }

 private:
  SurfaceGrid surfaces_;
  HubDirections directions_;
};

}  // namespace refine
