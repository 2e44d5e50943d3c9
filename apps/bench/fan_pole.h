#pragma once
// Issue 15's fan pole: a mesh with two vertices of very high valence, to show whether any step
// becomes quadratic in the valence.
#include "refine/mesh/triangle_soup.h"
#include "refine/phantom/phantom.h"

namespace refine::bench {

// A double cone inside `sphere`: a ring of `valence` vertices on its equator at 0.95 of its
// radius, joined to two poles on its axis at 0.95 of the radius above and below. Each pole has
// `valence` triangles; every triangle is a needle from a pole to a ring edge.
TriangleSoup make_fan_pole_mesh(const Ellipsoid& sphere, int valence);

}  // namespace refine::bench
