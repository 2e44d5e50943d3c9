#include "itk_gradient_pass.h"

#include <itkGradientMagnitudeRecursiveGaussianImageFilter.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkNrrdImageIOFactory.h>

#include <chrono>

namespace refine::bench {

double time_itk_gradient_magnitude(const std::string& volume_path, double sigma_mm) {
  itk::NrrdImageIOFactory::RegisterOneFactory();
  using Image = itk::Image<float, 3>;
  auto reader = itk::ImageFileReader<Image>::New();
  reader->SetFileName(volume_path);
  reader->Update();
  auto filter = itk::GradientMagnitudeRecursiveGaussianImageFilter<Image, Image>::New();
  filter->SetInput(reader->GetOutput());
  filter->SetSigma(sigma_mm);
  const auto t0 = std::chrono::steady_clock::now();
  filter->Update();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace refine::bench
