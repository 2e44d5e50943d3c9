#include "refine/volume/gaussian_sampler.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <variant>
#include <vector>

// The vector helpers below are always inlined; GCC's note on passing 64-byte vectors without
// AVX-512 concerns calls that never happen.
#pragma GCC diagnostic ignored "-Wpsabi"

// GCC's ifunc dispatch needs x86 and an ELF loader; elsewhere the one portable copy.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__)
#define REFINE_PER_CPU_CLONES [[gnu::target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")]]
#else
#define REFINE_PER_CPU_CLONES
#endif

namespace refine {
namespace {

constexpr int kMaxTaps = 256;

// Weights of the sampled Gaussian and its first two derivatives along one axis, in voxel
// units, for taps first..first+count-1 around the continuous coordinate x.
template <typename Real>
struct AxisKernel {
  int first = 0;
  int count = 0;
  Real w0[kMaxTaps], w1[kMaxTaps], w2[kMaxTaps];
};

// The sampled, truncated kernels are corrected to exact discrete moments: the smoothing
// kernel sums to 1, the first derivative is exact on constants and ramps, the second on
// constants, ramps and parabolas. Without this a 3 sigma truncation leaves a Laplacian of
// about 1e-3 of the background level, which the curvature correction reads as a bend on
// dark-inside objects; with it, truncation only drops the kernel's far tails.
template <typename Real>
void build_axis(AxisKernel<Real>& k, double x, double sigma_vox, double truncation, int order) {
  // Callers keep within 120 voxels (ScaleSpaceEdgeDetector refuses larger kernels).
  const double radius = std::min(truncation * sigma_vox, 120.0);
  k.first = static_cast<int>(std::floor(x - radius));
  const int last = static_cast<int>(std::ceil(x + radius));
  k.count = last - k.first + 1;
  const double inv_s2 = 1.0 / (sigma_vox * sigma_vox);
  double g[kMaxTaps], u[kMaxTaps];
  // The corrections need the kernel's moments sum u^k g, k = 0..4: one pass with independent
  // sums (a pass per correction waited on one long chain of additions each), then the
  // weights tap by tap.
  double m0 = 0, m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  // exp(-u^2 / 2s^2) by its exact recurrence in u -> u + 1 (two exp calls a row instead of
  // one a tap; the rounding of 2 x 120 products is ~1e-14 relative). Kernels far narrower
  // than a voxel would take the recurrence's factors out of double's range: exp per tap.
  const double u0 = k.first - x;
  const bool recurrence = 0.5 * (radius + 2) * (radius + 2) * inv_s2 < 600;
  double gi = std::exp(-0.5 * u0 * u0 * inv_s2);
  double ratio = std::exp(-(u0 + 0.5) * inv_s2);  // g(u + 1) / g(u) at u = u0
  const double ratio_step = std::exp(-inv_s2);
  for (int i = 0; i < k.count; ++i) {
    const double ui = u0 + i;  // tap position relative to the sample point
    u[i] = ui;
    const double gu = recurrence ? gi : std::exp(-0.5 * ui * ui * inv_s2);
    g[i] = gu;
    gi *= ratio;
    ratio *= ratio_step;
    const double u2 = ui * ui;
    m0 += gu;
    m1 += ui * gu;
    m2 += u2 * gu;
    m3 += u2 * ui * gu;
    m4 += u2 * u2 * gu;
  }
  const double inv_m0 = 1.0 / m0;
  for (int i = 0; i < k.count; ++i) k.w0[i] = static_cast<Real>(g[i] * inv_m0);
  if (order >= 1) {
    // w1 = u g / s^2 less its response to a constant, scaled to slope 1 on a ramp.
    const double c = m1 * inv_s2 * inv_m0;
    const double m = m2 * inv_s2 - c * m1;
    const double scale = 1.0 / m;
    for (int i = 0; i < k.count; ++i)
      k.w1[i] = static_cast<Real>((u[i] * inv_s2 - c) * g[i] * scale);
  }
  if (order >= 2) {
    // w2 = (u^2 / s^2 - 1) g / s^2 less its constant and linear responses, scaled so that a
    // parabola u^2 gives 2.
    const double c = (m2 * inv_s2 - m0) * inv_s2 * inv_m0;
    const double mean = m1 * inv_m0;
    const double l = (m3 * inv_s2 - m1) * inv_s2 - c * m1;
    const double denom = m2 - m1 * mean;
    const double q = (m4 * inv_s2 - m2) * inv_s2 - c * m2 - l * (m3 - mean * m2) / denom;
    const double scale = 2.0 / q;
    for (int i = 0; i < k.count; ++i) {
      const double w = ((u[i] * u[i] * inv_s2 - 1.0) * inv_s2 - c - l * (u[i] - mean) / denom);
      k.w2[i] = static_cast<Real>(w * g[i] * scale);
    }
  }
}

// Derivatives in the grid's own axes, voxel units: d<x><y><z> = derivative order per axis.
struct LocalJet {
  double d000 = 0, d100 = 0, d010 = 0, d001 = 0;
  double d200 = 0, d020 = 0, d002 = 0, d110 = 0, d101 = 0, d011 = 0;
};

// Sixteen floats: one AVX-512 register, two AVX2 ones, four SSE2 ones.
constexpr int kLane = 16;
using Lane = float __attribute__((vector_size(4 * kLane)));
template <typename Voxel>
struct VoxelLane;
template <>
struct VoxelLane<float> {
  using type = float __attribute__((vector_size(4 * kLane)));
};
template <>
struct VoxelLane<std::int16_t> {
  using type = std::int16_t __attribute__((vector_size(2 * kLane)));
};
template <>
struct VoxelLane<std::uint16_t> {
  using type = std::uint16_t __attribute__((vector_size(2 * kLane)));
};
template <>
struct VoxelLane<std::int8_t> {
  using type = std::int8_t __attribute__((vector_size(kLane)));
};
template <>
struct VoxelLane<std::uint8_t> {
  using type = std::uint8_t __attribute__((vector_size(kLane)));
};

// Integer voxels are converted to float as each kernel row is read: their values are exact in
// float, so the result is bit for bit that of a float copy of the volume, and the volume
// stays at 1 or 2 bytes per voxel in memory.
template <typename Voxel>
[[gnu::always_inline]] inline Lane load_lane(const Voxel* r) {
  typename VoxelLane<Voxel>::type v;
  std::memcpy(&v, r, sizeof v);
  return __builtin_convertvector(v, Lane);
}

// The taps of one block of at most kBlock columns of the x kernel, from column x0 on. Nearly
// all of the work is the first pass (count^3 taps against count^2 and count for the others).
// It runs along z and y with whole x-rows as vectors: every tap is one vertical
// multiply-add over contiguous voxels, no per-row horizontal sum. The row sums stay in
// registers through the y pass: kept in memory, each row's multiply-add waited for the last
// row's to be stored and loaded back, and that chain, not the arithmetic, set the cost of a
// sample (a sigma-3 Hessian took 5.1 us, now 2.5). It accumulates in float (sums of at most a
// few hundred products, ~1e-6 relative, far below the noise of any scan); the last pass,
// along x, is in double.
constexpr int kBlockLanes = 2;
constexpr int kBlock = kBlockLanes * kLane;

template <int Order, int Lanes, typename Voxel>
[[gnu::always_inline]] inline void convolve_block(const Voxel* data, const Volume& volume,
                                                  const AxisKernel<double>& kx, int x0,
                                                  const AxisKernel<float>& ky,
                                                  const AxisKernel<float>& kz, LocalJet& sum) {
  const auto& size = volume.size();
  const int columns = std::min(kBlock, kx.count - x0);
  const int first = kx.first + x0;
  const bool x_clamped = first < 0 || first + Lanes * kLane > size[0];
  Lane q00[Lanes] = {}, q10[Lanes] = {}, q01[Lanes] = {};
  Lane q20[Lanes] = {}, q11[Lanes] = {}, q02[Lanes] = {};
  Voxel gathered[kBlock];
  for (int c = 0; c < kz.count; ++c) {
    const int z = std::clamp(kz.first + c, 0, size[2] - 1);
    Lane p0[Lanes] = {}, p1[Lanes] = {}, p2[Lanes] = {};
    for (int b = 0; b < ky.count; ++b) {
      const int y = std::clamp(ky.first + b, 0, size[1] - 1);
      const Voxel* row = data + volume.offset(0, y, z);
      const Voxel* r = gathered;
      if (x_clamped) {  // border voxels replicated, also into the padding
        for (int a = 0; a < Lanes * kLane; ++a)
          gathered[a] = row[std::clamp(first + a, 0, size[0] - 1)];
      } else {
        r = row + first;
      }
      const float w0 = ky.w0[b];
      const float w1 = Order >= 1 ? ky.w1[b] : 0.0f;
      const float w2 = Order >= 2 ? ky.w2[b] : 0.0f;
      for (int l = 0; l < Lanes; ++l) {
        const Lane x = load_lane(r + kLane * l);
        p0[l] += w0 * x;
        if constexpr (Order >= 1) p1[l] += w1 * x;
        if constexpr (Order >= 2) p2[l] += w2 * x;
      }
    }
    const float z0 = kz.w0[c];
    const float z1 = Order >= 1 ? kz.w1[c] : 0.0f;
    const float z2 = Order >= 2 ? kz.w2[c] : 0.0f;
    for (int l = 0; l < Lanes; ++l) {
      q00[l] += z0 * p0[l];
      if constexpr (Order >= 1) {
        q10[l] += z0 * p1[l];
        q01[l] += z1 * p0[l];
      }
      if constexpr (Order >= 2) {
        q20[l] += z0 * p2[l];
        q11[l] += z1 * p1[l];
        q02[l] += z2 * p0[l];
      }
    }
  }
  float f00[Lanes * kLane], f10[Lanes * kLane], f01[Lanes * kLane];
  float f20[Lanes * kLane], f11[Lanes * kLane], f02[Lanes * kLane];
  std::memcpy(f00, q00, sizeof f00);
  if constexpr (Order >= 1) {
    std::memcpy(f10, q10, sizeof f10);
    std::memcpy(f01, q01, sizeof f01);
  }
  if constexpr (Order >= 2) {
    std::memcpy(f20, q20, sizeof f20);
    std::memcpy(f11, q11, sizeof f11);
    std::memcpy(f02, q02, sizeof f02);
  }
  LocalJet j;  // in registers, added to the sum once
  for (int a = 0; a < columns; ++a) {
    const double u0 = kx.w0[x0 + a];
    j.d000 += u0 * f00[a];
    if constexpr (Order >= 1) {
      const double u1 = kx.w1[x0 + a];
      j.d100 += u1 * f00[a];
      j.d010 += u0 * f10[a];
      j.d001 += u0 * f01[a];
      if constexpr (Order >= 2) {
        j.d200 += kx.w2[x0 + a] * f00[a];
        j.d020 += u0 * f20[a];
        j.d002 += u0 * f02[a];
        j.d110 += u1 * f10[a];
        j.d101 += u1 * f01[a];
        j.d011 += u0 * f11[a];
      }
    }
  }
  sum.d000 += j.d000, sum.d100 += j.d100, sum.d010 += j.d010, sum.d001 += j.d001;
  sum.d200 += j.d200, sum.d020 += j.d020, sum.d002 += j.d002;
  sum.d110 += j.d110, sum.d101 += j.d101, sum.d011 += j.d011;
}

// Kernels wider than a block (coarse capture scales on fine grids) in blocks along x.
template <int Order, typename Voxel>
[[gnu::always_inline]] inline LocalJet convolve(const Voxel* data, const Volume& volume,
                                                const AxisKernel<double>& kx,
                                                const AxisKernel<float>& ky,
                                                const AxisKernel<float>& kz) {
  LocalJet j;
  for (int x0 = 0; x0 < kx.count; x0 += kBlock)
    if (kx.count - x0 > kLane)
      convolve_block<Order, kBlockLanes>(data, volume, kx, x0, ky, kz, j);
    else
      convolve_block<Order, 1>(data, volume, kx, x0, ky, kz, j);
  return j;
}

template <typename Voxel>
[[gnu::always_inline]] inline LocalJet convolve_order(const Volume& volume,
                                                      const AxisKernel<double>& kx,
                                                      const AxisKernel<float>& ky,
                                                      const AxisKernel<float>& kz, int order) {
  const Voxel* data = std::get<std::vector<Voxel>>(volume.voxels()).data();
  return order == 0   ? convolve<0>(data, volume, kx, ky, kz)
         : order == 1 ? convolve<1>(data, volume, kx, ky, kz)
                      : convolve<2>(data, volume, kx, ky, kz);
}

// One copy of the convolutions per instruction set, chosen once at load time by the CPU
// (GCC's ifunc): with AVX2 and FMA the first pass takes 8 or 16 taps an instruction instead of
// SSE2's 4, which nearly halves ED's time. Every convolution is inlined here, so that no
// part of it runs in the baseline copy. Results differ between the copies by the rounding of
// fused multiply-adds (~1e-7 relative), never between runs or thread counts on one machine.
REFINE_PER_CPU_CLONES LocalJet convolve_any(const Volume& volume, const AxisKernel<double>& kx,
                                            const AxisKernel<float>& ky,
                                            const AxisKernel<float>& kz, int order) {
  switch (volume.voxel_type()) {
    case VoxelType::Int16:
      return convolve_order<std::int16_t>(volume, kx, ky, kz, order);
    case VoxelType::UInt16:
      return convolve_order<std::uint16_t>(volume, kx, ky, kz, order);
    case VoxelType::UInt8:
      return convolve_order<std::uint8_t>(volume, kx, ky, kz, order);
    case VoxelType::Int8:
      return convolve_order<std::int8_t>(volume, kx, ky, kz, order);
    case VoxelType::Float32:
      break;
  }
  return convolve_order<float>(volume, kx, ky, kz, order);
}

}  // namespace

GaussianSampler::GaussianSampler(const Volume& volume, double truncation)
    : volume_(volume), truncation_(truncation) {}

ScaleSpaceJet GaussianSampler::sample(const Vec3& world, double sigma_mm, int order,
                                      double truncation) const {
  ScaleSpaceJet jet;
  const Vec3 idx = volume_.world_to_index(world);
  jet.inside = volume_.contains_index(idx);
  const auto& size = volume_.size();
  // Far outside the grid (or NaN) there is nothing to sample; keeps tap indices in range.
  for (int a = 0; a < 3; ++a)
    if (!(idx[a] > -200.0 && idx[a] < size[a] + 200.0)) return jet;
  if (!(truncation > 0)) truncation = truncation_;
  const Vec3& sp = volume_.spacing();
  AxisKernel<double> kx;
  AxisKernel<float> ky, kz;
  build_axis(kx, idx.x, sigma_mm / sp.x, truncation, order);
  build_axis(ky, idx.y, sigma_mm / sp.y, truncation, order);
  build_axis(kz, idx.z, sigma_mm / sp.z, truncation, order);

  const LocalJet j = convolve_any(volume_, kx, ky, kz, order);
  jet.value = j.d000;
  if (order >= 1) {
    // Voxel-unit derivatives -> local millimetres -> world frame.
    const Vec3 local{j.d100 / sp.x, j.d010 / sp.y, j.d001 / sp.z};
    jet.gradient = mul(volume_.direction(), local);
  }
  if (order >= 2) {
    const double h[3][3] = {
        {j.d200 / (sp.x * sp.x), j.d110 / (sp.x * sp.y), j.d101 / (sp.x * sp.z)},
        {j.d110 / (sp.x * sp.y), j.d020 / (sp.y * sp.y), j.d011 / (sp.y * sp.z)},
        {j.d101 / (sp.x * sp.z), j.d011 / (sp.y * sp.z), j.d002 / (sp.z * sp.z)}};
    const Mat3& d = volume_.direction();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        double s = 0;
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) s += d[r][i] * h[i][k] * d[c][k];
        jet.hessian[r][c] = s;
      }
  }
  return jet;
}

}  // namespace refine
