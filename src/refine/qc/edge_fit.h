#pragma once
// How well the mesh fits the edges: the signed distance (mm, along the outward vertex normal)
// from a vertex to the edge the detector finds from it, searched within one final sigma as
// METHOD.md section 3's inaccuracy is (which averages the unsigned distance over triangle
// centroids). Positive: the edge lies outside the mesh.
//
// One search costs about a quarter of a millisecond, so a large mesh is measured on an evenly
// strided subset of vertices (as the protocol's inaccuracy is on triangles), and every other
// vertex takes the value of the measured vertex nearest to it along the mesh, for pictures.
#include <cstddef>
#include <vector>

#include "refine/mesh/triangle_soup.h"
#include "refine/ops/edge_detector.h"

namespace refine {

struct EdgeFit {
  std::vector<int> measured;               // the vertices searched from, ascending
  std::vector<double> measured_signed_mm;  // theirs; NaN where no edge was found (flat, outside)
  std::vector<double> vertex_signed_mm;    // every vertex: its own or its nearest measured one's
  EdgeStatusCounts status;                 // of the measured vertices
  double mean_abs_mm = 0;                  // over the measured vertices with an edge
  double p95_abs_mm = 0;
  int worst_vertex = -1;  // largest |distance| among them; -1 when none has an edge
};

// `max_vertices` 0: every vertex.
EdgeFit measure_edge_fit(const TriangleSoup& mesh, const ScaleSpaceEdgeDetector& detector,
                         int threads, std::size_t max_vertices = 0);

}  // namespace refine
