#include "sampler_bench.h"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include "refine/volume/gaussian_sampler.h"
#include "refine/volume/volume.h"

namespace refine::bench {

void time_sampler() {
  constexpr int n = 256;
  VoxelBuffer buffer = make_voxel_buffer(VoxelType::Int16, std::size_t{n} * n * n);
  std::mt19937 rng(1);
  for (auto& x : std::get<std::vector<std::int16_t>>(buffer))
    x = static_cast<std::int16_t>(rng() % 2000);
  const Mat3 identity{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  const Volume volume({n, n, n}, {1, 1, 1}, {0, 0, 0}, identity, std::move(buffer));
  const GaussianSampler sampler(volume);
  struct Case {
    const char* use;
    double sigma;
    int order;
    double truncation;  // 0: the sampler's 4 sigma
  };
  // ED's kernels at 1 mm voxels and D = 3 mm (see edge_detector.h).
  const Case cases[] = {{"capture window, sigma 2.52, 3-sigma kernel", 2.52, 1, 3},
                        {"final window / bias probes, sigma 1.5", 1.5, 1, 0},
                        {"root along the line, Hessian at sigma 1.5", 1.5, 2, 0},
                        {"curvature, Hessian at sigma 3", 3.0, 2, 0},
                        {"thin-wall scan, sigma 1, 3-sigma kernel", 1.0, 1, 3}};
  std::printf("%-48s %10s\n", "sampler (1 thread, 256^3 int16)", "us/sample");
  for (const Case& c : cases) {
    std::uniform_real_distribution<double> anywhere(40, n - 40);
    std::normal_distribution<double> step(0, 0.3);
    constexpr int samples = 200000;
    double checksum = 0;
    Vec3 p;
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < samples; ++i) {
      if (i % 20 == 0) p = {anywhere(rng), anywhere(rng), anywhere(rng)};
      p = p + Vec3{step(rng), step(rng), step(rng)};
      const ScaleSpaceJet j = sampler.sample(p, c.sigma, c.order, c.truncation);
      checksum += j.value + j.gradient.x;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%-48s %10.3f   (checksum %.6g)\n", c.use, s / samples * 1e6, checksum);
  }
}

}  // namespace refine::bench
