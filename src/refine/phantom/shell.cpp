#include "refine/phantom/shell.h"

#include <utility>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"

namespace refine {

Ellipsoid CtShell::outer() const {
  Ellipsoid e;
  e.centre = centre;
  e.semi_axes = {outer_radius, outer_radius, outer_radius};
  e.intensity = bone - outside;
  return e;
}

Ellipsoid CtShell::inner() const {
  const double r = outer_radius - wall;
  Ellipsoid e;
  e.centre = centre;
  e.semi_axes = {r, r, r};
  e.intensity = cavity - bone;
  return e;
}

void CtShell::add_to(PhantomSpec& spec) const {
  if (!(wall > 0) || !(wall < outer_radius))
    throw InvalidParameter("shell wall must be > 0 and less than the outer radius");
  spec.background = outside;
  spec.objects.push_back(outer());
  spec.objects.push_back(inner());
}

double CtShell::outer_error(const Vec3& p) const {
  return signed_distance(outer(), p);
}

double CtShell::inner_error(const Vec3& p) const {
  return -signed_distance(inner(), p);
}

Mesh cavity_initial_mesh(const CtShell& shell, const InitialMeshSpec& spec) {
  TriangleSoup m = initial_mesh(shell.inner(), spec).to_soup();
  for (Triangle& t : m.triangles) std::swap(t[1], t[2]);
  return Mesh::from_soup(m, "the shell phantom's cavity mesh");
}

}  // namespace refine
