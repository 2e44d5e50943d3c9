#include "refine/qc/edge_fit.h"

#include <algorithm>
#include <cmath>

#include "refine/core/parallel.h"
#include "refine/mesh/mesh_checks.h"

namespace refine {

EdgeFit measure_edge_fit(const Mesh& mesh, const ScaleSpaceEdgeDetector& detector, int threads) {
  const std::vector<Vec3> normals = vertex_normals(mesh);
  const std::size_t n = mesh.positions.size();
  EdgeFit fit;
  fit.signed_mm.assign(n, NAN);
  std::vector<EdgeStatus> status(n);
  parallel_for(n, threads, [&](std::size_t v) {
    const Vec3& p = mesh.positions[v];
    const EdgeLocation e = detector.locate(p, detector.final_sigma_mm());
    status[v] = e.status;
    const Vec3 d = e.position - p;
    if (e.status == EdgeStatus::Found || e.status == EdgeStatus::Crowded)
      fit.signed_mm[v] = std::copysign(norm(d), dot(d, normals[v]));
  });
  std::vector<double> abs_mm;
  double worst = -1;
  for (std::size_t v = 0; v < n; ++v) {  // fixed order: independent of the thread count
    fit.status.add(status[v]);
    if (std::isnan(fit.signed_mm[v])) continue;
    const double a = std::abs(fit.signed_mm[v]);
    abs_mm.push_back(a);
    fit.mean_abs_mm += a;
    if (a > worst) worst = a, fit.worst_vertex = static_cast<int>(v);
  }
  if (!abs_mm.empty()) {
    fit.mean_abs_mm /= static_cast<double>(abs_mm.size());
    auto at = abs_mm.begin() + static_cast<std::ptrdiff_t>(0.95 * double(abs_mm.size() - 1));
    std::nth_element(abs_mm.begin(), at, abs_mm.end());
    fit.p95_abs_mm = *at;
  }
  return fit;
}

}  // namespace refine
