#pragma once
// The scanner's point-spread function as the edge detector uses it: a Gaussian with one
// standard deviation per grid axis (in-plane and through-plane blur differ on most CT and MR
// protocols), either given by the user or estimated from the image (blur_estimator.h).
#include <string>

#include "refine/core/vec3.h"
#include "refine/volume/volume.h"

namespace refine {

struct PointSpreadFunction {
  // Estimate the blur from the image at the first ED (`--psf auto`, the default).
  bool automatic = true;
  // Standard deviation (mm) along grid axes i, j, k; used when not automatic, and holding
  // the estimate once it is made.
  Vec3 sigma_mm{0, 0, 0};
};

// "auto" (any case), one decimal number (isotropic, mm) or three comma-separated ones (per
// grid axis, mm).
// Throws InvalidParameter naming the text when it is none of these or a value is negative
// or not finite.
PointSpreadFunction parse_point_spread(const std::string& text);
// The inverse of parse_point_spread: "auto", one number or three, each with 17 significant
// digits (so that they read back exactly: 1.2 is written 1.1999999999999999).
std::string format_point_spread(const PointSpreadFunction& psf);

// The blur's covariance (mm^2) in world coordinates: the PSF per grid axis plus each voxel's
// partial-volume box (spacing^2 / 12 along its axis), rotated by the volume's direction.
Mat3 intrinsic_blur_covariance(const Volume& volume, const Vec3& psf_sigma_mm);

// u^T M v
inline double quadratic_form(const Mat3& m, const Vec3& u, const Vec3& v) {
  return dot(u, mul(m, v));
}

}  // namespace refine

namespace refine {

// Signed distance along the gradient direction from the gradient maximum of a blurred curved
// edge to the edge itself: the exact blurred-ball dislocation s^2 H - (1 - sqrt(1 - 4 s^4 H^4))
// / (2H) for total blur variance s2 and isophote mean curvature h (signed so that the
// maximum lies at -s^2 h along the gradient; negative on a bright ball).
double blurred_ball_shift(double s2, double h);

}  // namespace refine
