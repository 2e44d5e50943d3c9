#include "refine/volume/gaussian_sampler.h"

#include <algorithm>
#include <cmath>

namespace refine {
namespace {

// Weights of the sampled Gaussian and its first two derivatives along one axis, in voxel
// units, for taps first..first+count-1 around the continuous coordinate x.
struct AxisKernel {
  int first = 0;
  int count = 0;
  double w0[256], w1[256], w2[256];
};

void build_axis(AxisKernel& k, double x, double sigma_vox, double truncation, int order) {
  const double radius = std::min(truncation * sigma_vox, 120.0);
  k.first = static_cast<int>(std::floor(x - radius));
  const int last = static_cast<int>(std::ceil(x + radius));
  k.count = last - k.first + 1;
  const double inv_s2 = 1.0 / (sigma_vox * sigma_vox);
  const double norm = 1.0 / (std::sqrt(2.0 * M_PI) * sigma_vox);
  for (int i = 0; i < k.count; ++i) {
    const double t = x - (k.first + i);
    const double g = norm * std::exp(-0.5 * t * t * inv_s2);
    k.w0[i] = g;
    if (order >= 1) k.w1[i] = -t * inv_s2 * g;
    if (order >= 2) k.w2[i] = (t * t * inv_s2 - 1.0) * inv_s2 * g;
  }
}

}  // namespace

GaussianSampler::GaussianSampler(const Volume& volume, double truncation)
    : volume_(volume), truncation_(truncation) {}

ScaleSpaceJet GaussianSampler::sample(const Vec3& world, double sigma_mm, int order) const {
  ScaleSpaceJet jet;
  const Vec3 idx = volume_.world_to_index(world);
  jet.inside = volume_.contains_index(idx);
  const auto& size = volume_.size();
  // Far outside the grid (or NaN) there is nothing to sample; keeps tap indices in range.
  for (int a = 0; a < 3; ++a)
    if (!(idx[a] > -200.0 && idx[a] < size[a] + 200.0)) return jet;
  const Vec3& sp = volume_.spacing();
  AxisKernel kx, ky, kz;
  build_axis(kx, idx.x, sigma_mm / sp.x, truncation_, order);
  build_axis(ky, idx.y, sigma_mm / sp.y, truncation_, order);
  build_axis(kz, idx.z, sigma_mm / sp.z, truncation_, order);

  // Border voxels are replicated: clamp every tap index once.
  int xi[256], yi[256], zi[256];
  for (int i = 0; i < kx.count; ++i) xi[i] = std::clamp(kx.first + i, 0, size[0] - 1);
  for (int i = 0; i < ky.count; ++i) yi[i] = std::clamp(ky.first + i, 0, size[1] - 1);
  for (int i = 0; i < kz.count; ++i) zi[i] = std::clamp(kz.first + i, 0, size[2] - 1);
  const bool x_clamped = kx.first < 0 || kx.first + kx.count > size[0];
  const int x0 = kx.first;

  // Names: d<x><y><z> is the derivative order along each local axis.
  double d000 = 0, d100 = 0, d010 = 0, d001 = 0, d200 = 0, d020 = 0, d002 = 0, d110 = 0, d101 = 0,
         d011 = 0;
  const float* data = volume_.data().data();
  for (int c = 0; c < kz.count; ++c) {
    double a00 = 0, a10 = 0, a01 = 0, a20 = 0, a11 = 0, a02 = 0;
    for (int b = 0; b < ky.count; ++b) {
      const float* row = data + volume_.offset(0, yi[b], zi[c]);
      double s0 = 0, s1 = 0, s2 = 0;
      if (!x_clamped) {
        const float* r = row + x0;
        for (int a = 0; a < kx.count; ++a) {
          const double v = r[a];
          s0 += v * kx.w0[a];
          if (order >= 1) s1 += v * kx.w1[a];
          if (order >= 2) s2 += v * kx.w2[a];
        }
      } else {
        for (int a = 0; a < kx.count; ++a) {
          const double v = row[xi[a]];
          s0 += v * kx.w0[a];
          if (order >= 1) s1 += v * kx.w1[a];
          if (order >= 2) s2 += v * kx.w2[a];
        }
      }
      a00 += ky.w0[b] * s0;
      if (order >= 1) {
        a10 += ky.w0[b] * s1;
        a01 += ky.w1[b] * s0;
      }
      if (order >= 2) {
        a20 += ky.w0[b] * s2;
        a11 += ky.w1[b] * s1;
        a02 += ky.w2[b] * s0;
      }
    }
    d000 += kz.w0[c] * a00;
    if (order >= 1) {
      d100 += kz.w0[c] * a10;
      d010 += kz.w0[c] * a01;
      d001 += kz.w1[c] * a00;
    }
    if (order >= 2) {
      d200 += kz.w0[c] * a20;
      d020 += kz.w0[c] * a02;
      d002 += kz.w2[c] * a00;
      d110 += kz.w0[c] * a11;
      d101 += kz.w1[c] * a10;
      d011 += kz.w1[c] * a01;
    }
  }
  jet.value = d000;
  if (order >= 1) {
    // Voxel-unit derivatives -> local millimetres -> world frame.
    const Vec3 local{d100 / sp.x, d010 / sp.y, d001 / sp.z};
    jet.gradient = mul(volume_.direction(), local);
  }
  if (order >= 2) {
    const double h[3][3] = {{d200 / (sp.x * sp.x), d110 / (sp.x * sp.y), d101 / (sp.x * sp.z)},
                            {d110 / (sp.x * sp.y), d020 / (sp.y * sp.y), d011 / (sp.y * sp.z)},
                            {d101 / (sp.x * sp.z), d011 / (sp.y * sp.z), d002 / (sp.z * sp.z)}};
    const Mat3& d = volume_.direction();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        double s = 0;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) s += d[r][i] * h[i][j] * d[c][j];
        jet.hessian[r][c] = s;
      }
  }
  return jet;
}

}  // namespace refine
