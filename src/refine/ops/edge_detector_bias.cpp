// ED's bias correction where its probes cannot read the field. The probes 2.5 blur sigmas
// either side of an edge read the log-slope of a smooth multiplicative field along the normal
// (edge_dislocation.cpp), but only where the surface stays near the probe line; on strongly
// curved parts (an ellipsoid's 4.8 mm tips under 2.3 mm of blur) no field was corrected, and a
// 15 % field left them -0.09 mm off. The field is smooth over the object: its gradient is
// fitted to the readings of the neighbours, whose normals differ, and gives the field's slope
// along this vertex's normal.
#include <algorithm>
#include <cmath>

#include "refine/mesh/mesh.h"
#include "refine/ops/edge_detector.h"

namespace refine {
namespace {

// The neighbourhood grows ring by ring until it holds this many readings, or this many rings.
constexpr int kBorrowReadings = 40;
constexpr int kBorrowRings = 8;
// The fit's variance along the vertex's normal may be this many times that of a mean of as
// many readings along it (neighbours' normals within about 75 degrees of its own); beyond
// that they do not span it. At 4 half of the ellipsoid's tip vertices were left without a
// field (tips -0.057 mm), at 16 a tenth (-0.044), at 50 none (-0.039).
constexpr double kMaxVarianceFactor = 16.0;

}  // namespace

int ScaleSpaceEdgeDetector::borrow_bias_fields(const Mesh& mesh,
                                               std::vector<EdgeLocation>& found) const {
  const std::size_t n = mesh.n_vertices();
  std::vector<int> borrowing;
  for (std::size_t v = 0; v < n; ++v)
    if (found[v].status == EdgeStatus::Found && found[v].correction.borrows_bias &&
        is_finite(found[v].normal) && found[v].correction.normal_variance > 0)
      borrowing.push_back(static_cast<int>(v));
  if (borrowing.empty()) return 0;
  int moved = 0;
  const double limit = kMaxBiasLogGradientPerVoxel / voxel_length_;
  std::vector<char> seen(n, 0);
  for (const int v : borrowing) {
    // Readings ring by ring (breadth first, in index order within a ring: deterministic).
    std::vector<int> frontier = {v}, visited = {v}, readings;
    seen[v] = 1;
    for (int r = 0; r < kBorrowRings && static_cast<int>(readings.size()) < kBorrowReadings; ++r) {
      std::vector<int> next;
      for (const int u : frontier)
        for (const VertexHandle h : mesh.vv_range(VertexHandle(u)))
          if (!seen[h.idx()]) {
            seen[h.idx()] = 1;
            next.push_back(h.idx());
          }
      std::sort(next.begin(), next.end());
      for (const int w : next)
        if (std::isfinite(found[w].correction.bias_log_slope) && is_finite(found[w].normal))
          readings.push_back(w);
      visited.insert(visited.end(), next.begin(), next.end());
      frontier.swap(next);
    }
    for (const int u : visited) seen[u] = 0;
    if (static_cast<int>(readings.size()) < kBorrowReadings / 4) continue;
    // Least squares for the log-field's gradient g: sum (n_u . g - slope_u)^2.
    Mat3 normal_matrix{};
    Vec3 rhs;
    for (const int u : readings) {
      const Vec3 w = normalized(found[u].normal);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) normal_matrix[a][b] += w[a] * w[b];
      rhs += w * found[u].correction.bias_log_slope;
    }
    const Mat3 inv = inverse(normal_matrix);
    const Vec3 w = normalized(found[v].normal);
    const double variance = quadratic_form(inv, w, w);
    if (!(variance > 0) || variance * static_cast<double>(readings.size()) > kMaxVarianceFactor)
      continue;
    double slope = dot(w, mul(inv, rhs));
    if (!(std::abs(slope) < limit)) continue;
    // No steeper than the steepest reading it is fitted to: on a real scan the probes' readings
    // are partly the tissues' own contrast, and an extrapolated slope at an ear or a sulcus
    // moved vertices far enough to leave 7-degree triangles behind.
    double steepest = 0;
    for (const int u : readings)
      steepest = std::max(steepest, std::abs(found[u].correction.bias_log_slope));
    slope = std::clamp(slope, -steepest, steepest);
    const Vec3 p = found[v].position - w * (found[v].correction.normal_variance * slope);
    if (norm(p - mesh.position(v)) > params_.max_distance_mm) continue;
    found[v].position = p;
    ++moved;
  }
  return moved;
}

}  // namespace refine
