#pragma once
// Closing the holes of a repaired mesh. Real tools leave them: marching cubes is open where the
// scan cuts the object, decimation and the repair's splitting of non-manifold edges leave
// small holes, and a mesh with holes has no inside for volume measurement, finite elements,
// 3D printing or a labelmap. Each boundary loop is filled by the triangulation of least
// dihedral angle, then least area (Liepa, "Filling holes in meshes", SGP 2003), refined to
// the loop's edge length and faired (the patch's new vertices at the mean of their
// neighbours), as pmp-library and CGAL's Polygon Mesh Processing do. Where no patch of a
// hole fits (most cross the mesh: decimation folds a hole's rim over it), the band of
// triangles around it (one or two rings) is replaced by the patch of the band's outer loop.
//
// A loop that lies at the scan's border (the object continues beyond the scan) is closed by a
// cap: a surface that no image edge supports, so its vertices are reported and ED leaves them
// where the fill put them. A patch that would cross the mesh is not made; where none fits, the
// hole may be widened (below), or it stays.
#include <functional>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

class Volume;

struct HoleFillParams {
  // A loop all of whose vertices lie within `border_reach_mm` of the box of this scan's voxel
  // centres (or outside it) gets a cap in the box's faces. Null: no loop is a cap.
  const Volume* volume = nullptr;
  double border_reach_mm = 0;
  // Where a hole is widened, its band may not take in a triangle with a corner here: a cap
  // made before (the excision fills again a mesh whose caps are triangles by then).
  std::function<bool(const Vec3&)> pinned;
};

struct HoleFillStats {
  int filled = 0;     // loops closed, caps included
  int capped = 0;     // of them, loops at the scan's border
  int left_open = 0;  // loops no patch could close without crossing the mesh or itself
  int added_vertices = 0, added_triangles = 0;
  // Of the filled, holes none of whose own patches fitted, closed by the patch of a wider loop
  // instead: the triangles around them that it replaced, and the vertices only those used.
  int widened = 0, replaced_triangles = 0, dropped_vertices = 0;
  std::vector<int> cap_vertices;  // the new vertices of the caps, ascending
};

// `mesh` must be a consistently oriented 2-manifold (repair_mesh's result). New vertices are
// appended, so the others keep their numbers, unless a hole was widened: then the vertices
// only its replaced triangles used are dropped and the rest renumbered in order.
HoleFillStats fill_holes(TriangleSoup& mesh, const HoleFillParams& params);

// The loops of boundary edges, each in the order of its triangles' edges.
std::vector<std::vector<int>> boundary_loops(const TriangleSoup& mesh);

}  // namespace refine
