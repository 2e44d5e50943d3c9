#pragma once
// A CT-like spherical shell, the cortical bone of issue 12: outside, a wall (bone) and a
// cavity (marrow) of their own intensities, with the analytic distances to both surfaces.
#include "refine/phantom/phantom.h"

namespace refine {

class Mesh;

struct CtShell {
  Vec3 centre;
  double outer_radius = 20;  // mm
  double wall = 3;           // mm
  double outside = 0, bone = 1000, cavity = 300;

  Ellipsoid outer() const;  // intensities set to add up to the shell's (see add_to)
  Ellipsoid inner() const;
  // Appends the two spheres to spec (they overlap: intensities add) and sets its background.
  void add_to(PhantomSpec& spec) const;
  // Signed distance (mm) of p from the outer and from the inner surface, positive away from
  // the bone (outwards for the outer surface, into the cavity for the inner).
  double outer_error(const Vec3& p) const;
  double inner_error(const Vec3& p) const;
};

// The poor initial mesh of the inner surface, facing into the cavity (as a cavity's wall does).
Mesh cavity_initial_mesh(const CtShell& shell, const InitialMeshSpec& spec);

}  // namespace refine
