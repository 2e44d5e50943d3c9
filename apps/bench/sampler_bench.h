#pragma once

namespace refine::bench {

// Microseconds per GaussianSampler::sample at the scales and orders ED uses, on a 256^3
// 16-bit noise volume, along random walks (consecutive samples near each other, as a
// vertex's are). One thread; prints a row per case.
void time_sampler();

}  // namespace refine::bench
