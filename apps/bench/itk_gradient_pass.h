#pragma once
// What a naive detector pays per scale: one full-volume Gaussian gradient-magnitude pass
// with ITK (GradientMagnitudeRecursiveGaussianImageFilter) on the benchmark's volume.
#include <string>

namespace refine::bench {

// Reads the volume with ITK and returns the wall time (s) of the filter alone.
double time_itk_gradient_magnitude(const std::string& volume_path, double sigma_mm);

}  // namespace refine::bench
