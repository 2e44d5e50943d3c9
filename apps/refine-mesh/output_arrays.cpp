#include "output_arrays.h"

#include <algorithm>
#include <cmath>

#include "refine/core/parallel.h"
#include "refine/quality/quality.h"

namespace refine {

void add_output_arrays(MeshWriteOptions& options, const Mesh& refined,
                       const std::vector<Vec3>& input_positions,
                       const ScaleSpaceEdgeDetector& detector, bool remeshed, int threads) {
  options.vertex_arrays.push_back({"edge_strength", detector.edge_strengths(refined)});
  NamedArray status{"edge_status", {}}, held{"held_back", {}};
  static_assert(static_cast<int>(EdgeStatus::NotDetected) == 7, "the README lists the codes");
  for (const VertexHandle v : refined.vertices()) {
    status.values.push_back(static_cast<double>(refined.edge_status(v)));
    held.values.push_back(refined.held_back(v) ? 1.0 : 0.0);
  }
  options.vertex_arrays.push_back(std::move(status));
  options.vertex_arrays.push_back(std::move(held));
  // The thin-wall thickness map, NaN where no wall was fitted; left out where none was.
  const std::vector<double> wall = refined.wall_thickness_per_vertex();
  if (std::any_of(wall.begin(), wall.end(), [](double w) { return std::isfinite(w); }))
    options.vertex_arrays.push_back({"wall_thickness_mm", wall});
  NamedArray cap{"scan_cap", {}};
  for (const VertexHandle v : refined.vertices()) cap.values.push_back(refined.on_scan_cap(v));
  if (std::any_of(cap.values.begin(), cap.values.end(), [](double c) { return c != 0; }))
    options.vertex_arrays.push_back(std::move(cap));
  if (!remeshed) {  // the same vertices as the input's
    NamedArray moved{"distance_moved", {}};
    for (std::size_t v = 0; v < input_positions.size(); ++v)
      moved.values.push_back(norm(refined.position(v) - input_positions[v]));
    options.vertex_arrays.push_back(std::move(moved));
  }
  // Each triangle's on its own (the angles' arctangents: 0.9 s serial at 5M triangles).
  NamedArray q_area{"q_area", std::vector<double>(refined.n_faces())},
      min_angle{"min_angle_deg", std::vector<double>(refined.n_faces())};
  parallel_for(refined.n_faces(), threads, [&](std::size_t f) {
    const Triangle t = refined.triangle(f);
    const auto q =
        triangle_quality(refined.position(t[0]), refined.position(t[1]), refined.position(t[2]));
    q_area.values[f] = q.q_area;
    min_angle.values[f] = q.min_angle_deg;
  });
  options.triangle_arrays = {std::move(q_area), std::move(min_angle)};
}

}  // namespace refine
