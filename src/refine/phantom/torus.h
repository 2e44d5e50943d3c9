#pragma once
// The torus phantom object: genus 1, with convex and saddle-shaped parts, so that a biased
// torus tests the detector's curvature and bias corrections where an ellipsoid cannot.
#include "refine/phantom/phantom.h"

namespace refine {

class Mesh;

// Exact signed distance (mm), negative inside.
double signed_distance(const Torus& t, const Vec3& p);

// Adds intensity * (fraction of each voxel inside t) to the voxels: along grid axis 0 the
// chord of each sub-row through the tube is found by bracketing and bisecting the signed
// distance to 1e-12 mm; over axes 1 and 2 a midpoint rule with spec.subsamples^2 rows.
void add_torus_partial_volume(const PhantomSpec& spec, const Torus& t, std::vector<float>& voxels);

// A closed genus-1 mesh around the torus: a (u, v) grid of about 4^subdivisions * 40
// vertices, spoiled like initial_mesh's sphere (flips, tangential jitter, normal offsets in
// [-D, D]).
Mesh initial_mesh(const Torus& t, const InitialMeshSpec& spec);

}  // namespace refine
