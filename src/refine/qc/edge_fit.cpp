#include "refine/qc/edge_fit.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {
namespace {

// Every vertex gets the value of the measured vertex it is fewest edges away from (ties: the
// one reached first in a breadth-first walk from all of them in index order).
std::vector<double> spread_over_mesh(const TriangleSoup& mesh, const std::vector<int>& sources,
                                     const std::vector<double>& values) {
  const std::size_t n = mesh.positions.size();
  std::vector<std::vector<int>> neighbours(n);
  for (const Triangle& t : mesh.triangles)
    for (int c = 0; c < 3; ++c) {  // both ways: a border edge is in one triangle only
      neighbours[t[c]].push_back(t[(c + 1) % 3]);
      neighbours[t[(c + 1) % 3]].push_back(t[c]);
    }
  std::vector<double> out(n, NAN);
  std::vector<char> reached(n, 0);
  std::queue<int> frontier;
  for (std::size_t i = 0; i < sources.size(); ++i) {
    out[sources[i]] = values[i];
    reached[sources[i]] = 1;
    frontier.push(sources[i]);
  }
  while (!frontier.empty()) {
    const int v = frontier.front();
    frontier.pop();
    for (int w : neighbours[v])
      if (!reached[w]) reached[w] = 1, out[w] = out[v], frontier.push(w);
  }
  return out;
}

}  // namespace

EdgeFit measure_edge_fit(const TriangleSoup& mesh, const ScaleSpaceEdgeDetector& detector,
                         int threads, std::size_t max_vertices) {
  const std::vector<Vec3> normals = vertex_normals(mesh);
  const std::size_t total = mesh.positions.size();
  const std::size_t n = max_vertices && total > max_vertices ? max_vertices : total;
  EdgeFit fit;
  fit.measured.resize(n);
  fit.measured_signed_mm.assign(n, NAN);
  std::vector<EdgeStatus> status(n);
  parallel_for(n, threads, [&](std::size_t i) {
    const int v = static_cast<int>(i * total / n);
    fit.measured[i] = v;
    const Vec3& p = mesh.positions[v];
    const EdgeLocation e = detector.locate(p, detector.final_sigma_mm());
    status[i] = e.status;
    const Vec3 d = e.position - p;
    if (e.status == EdgeStatus::Found || e.status == EdgeStatus::Crowded)
      fit.measured_signed_mm[i] = std::copysign(norm(d), dot(d, normals[v]));
  });
  std::vector<double> abs_mm;
  double worst = -1;
  for (std::size_t i = 0; i < n; ++i) {  // fixed order: independent of the thread count
    fit.status.add(status[i]);
    if (std::isnan(fit.measured_signed_mm[i])) continue;
    const double a = std::abs(fit.measured_signed_mm[i]);
    abs_mm.push_back(a);
    fit.mean_abs_mm += a;
    if (a > worst) worst = a, fit.worst_vertex = fit.measured[i];
  }
  if (!abs_mm.empty()) {
    fit.mean_abs_mm /= static_cast<double>(abs_mm.size());
    auto at = abs_mm.begin() + static_cast<std::ptrdiff_t>(0.95 * double(abs_mm.size() - 1));
    std::nth_element(abs_mm.begin(), at, abs_mm.end());
    fit.p95_abs_mm = *at;
  }
  fit.vertex_signed_mm = n == total ? fit.measured_signed_mm
                                    : spread_over_mesh(mesh, fit.measured, fit.measured_signed_mm);
  return fit;
}

}  // namespace refine
