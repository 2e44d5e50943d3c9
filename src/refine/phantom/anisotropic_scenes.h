#pragma once
// The scenes of issue 12's anisotropic rows, one definition for the tests and refine-accuracy:
// an object at a voxel index of a grid turned about z, so that physical space is not index
// space (non-unit, unequal spacing, an origin, a direction matrix).
#include "refine/core/vec3.h"
#include "refine/phantom/phantom.h"

namespace refine {

// Ellipsoid 30 x 20 x 12 mm on 0.8 x 0.8 x 2 mm voxels (96 x 72 x 26), the grid and the
// ellipsoid turned 0.5 rad about z, its centre at index (47.5, 35.5, 12.5); contrast 100.
PhantomSpec ellipsoid_on_anisotropic_grid(double psf_mm, double bias, double noise);

// A CT-like sphere of radius 15 mm (contrast 1000) on 0.6 x 0.6 x 2.5 mm voxels (64 x 64 x 20)
// at index (31.5, 31.5, 9.5), the grid turned `turn_rad` about z; PSF per grid axis.
PhantomSpec ct_sphere_on_anisotropic_grid(const Vec3& psf_axes_mm, double noise, double turn_rad);

}  // namespace refine
