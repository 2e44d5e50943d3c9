#pragma once
// How well the mesh fits the edges: for every vertex, the signed distance (mm, along the
// outward vertex normal) to the edge the detector finds from it, searched within one final
// sigma as METHOD.md section 3's inaccuracy is (which averages the unsigned distance over
// triangle centroids). Positive: the edge lies outside the mesh.
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"

namespace refine {

struct EdgeFit {
  std::vector<double> signed_mm;  // per vertex; NaN where no edge was found (flat, outside...)
  EdgeStatusCounts status;
  double mean_abs_mm = 0;  // over the vertices with an edge
  double p95_abs_mm = 0;
  int worst_vertex = -1;  // largest |distance|; -1 when no vertex has an edge
};

EdgeFit measure_edge_fit(const Mesh& mesh, const ScaleSpaceEdgeDetector& detector, int threads);

}  // namespace refine
