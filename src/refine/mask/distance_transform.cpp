#include "refine/mask/distance_transform.h"

#include <cstddef>
#include <limits>

#include "refine/core/parallel.h"

namespace refine {
namespace {

// One line: d[p] = min_q (s (p - q))^2 + f[q] over the q with f[q] < kFarSquaredMm.
// v holds the parabolas of the lower envelope, z the boundaries between them (index units).
void envelope_1d(const std::vector<double>& f, double s, std::vector<double>& d,
                 std::vector<int>& v, std::vector<double>& z) {
  const int n = static_cast<int>(f.size());
  const double s2 = s * s;
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (!(f[q] < kFarSquaredMm)) continue;
    const double fq = f[q] + s2 * q * q;
    double cut = -std::numeric_limits<double>::infinity();
    while (k >= 0) {
      const int r = v[k];
      cut = (fq - (f[r] + s2 * r * r)) / (2 * s2 * (q - r));
      if (cut > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : cut;
  }
  if (k < 0) {
    for (int p = 0; p < n; ++p) d[p] = kFarSquaredMm;
    return;
  }
  int j = 0;
  for (int p = 0; p < n; ++p) {
    while (j < k && z[j + 1] < p) ++j;
    const double e = s * (p - v[j]);
    d[p] = e * e + f[v[j]];
  }
}

// Runs envelope_1d over every line of the grid along `axis`, in place.
void transform_axis(std::vector<float>& dist, const std::array<int, 3>& n, double spacing, int axis,
                    int threads) {
  const std::size_t stride[3] = {1, static_cast<std::size_t>(n[0]),
                                 static_cast<std::size_t>(n[0]) * n[1]};
  // The two axes spanning the lines, the faster-varying first: neighbouring lines are
  // neighbours in memory.
  const int a = axis == 0 ? 1 : 0, b = axis == 2 ? 1 : 2;
  const int len = n[axis];
  parallel_for(static_cast<std::size_t>(n[a]) * n[b], threads, [&](std::size_t line) {
    thread_local std::vector<double> f, d, z;
    thread_local std::vector<int> v;
    f.resize(len);
    d.resize(len);
    z.resize(len);
    v.resize(len);
    const std::size_t ia = line % n[a], ib = line / n[a];
    const std::size_t base = ia * stride[a] + ib * stride[b];
    for (int p = 0; p < len; ++p) f[p] = dist[base + p * stride[axis]];
    envelope_1d(f, spacing, d, v, z);
    for (int p = 0; p < len; ++p)
      dist[base + p * stride[axis]] =
          d[p] < kFarSquaredMm ? static_cast<float>(d[p]) : kFarSquaredMm;
  });
}

}  // namespace

std::vector<float> squared_distance_mm(const InsideMask& mask, bool to_inside, int threads) {
  std::vector<float> dist(mask.inside.size());
  for (std::size_t v = 0; v < dist.size(); ++v)
    dist[v] = bool(mask.inside[v]) == to_inside ? 0.0f : kFarSquaredMm;
  const double spacing[3] = {mask.spacing.x, mask.spacing.y, mask.spacing.z};
  for (int axis = 0; axis < 3; ++axis)
    transform_axis(dist, mask.size, spacing[axis], axis, threads);
  return dist;
}

}  // namespace refine
