#pragma once
// Initial meshes from a scan alone: the iso-surface of a volume at a threshold, by marching
// tetrahedra over the Kuhn decomposition of every cube (six tetrahedra around its main
// diagonal, the same split on shared faces). Tetrahedra have no ambiguous configurations, so
// the result is a closed, consistently oriented 2-manifold, unlike marching cubes' output,
// whose ambiguous faces can pinch edges and vertices. Voxels beyond the grid count as
// outside, so surfaces that reach the border are closed there.
#include "refine/mask/inside_mask.h"
#include "refine/mesh/triangle_soup.h"
#include "refine/volume/volume.h"

namespace refine {

// Inside: voxel value >= threshold (or <= with `inside_below`). Vertices are placed by
// linear interpolation along the tetrahedron edges (kept 2 % away from the corners, so no
// triangle degenerates), in world coordinates; normals face the outside.
TriangleSoup isosurface(const Volume& field, double threshold, bool inside_below = false);

// The same with inside taken from `inside` (a mask of the field's grid after topology
// control); vertices on edges where the field does not cross the threshold go midway.
TriangleSoup isosurface(const Volume& field, double threshold, bool inside_below,
                        const InsideMask& inside);

// Keeps the connected component with the most triangles; returns how many were dropped.
int keep_largest_component(TriangleSoup& mesh);

}  // namespace refine
