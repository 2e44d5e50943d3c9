#pragma once
// One edge collapse with the guards RM uses, shared by RM's short-edge pass and the angle
// repair after ED (angle_repair.h): both ends of the edge merge at a given point.
#include <cmath>
#include <utility>

#include "refine/mesh/mesh.h"

namespace refine {

class TriangleIndex;

struct CollapseGuards {
  // No edge from the merged vertex may be longer (mm): RM's split would undo the collapse.
  double max_edge_mm = 0;
  // No surviving triangle may turn by more than this (degrees): a fold-over.
  double max_normal_change_deg = 30;
  // No surviving triangle may be worse than this or than the worst one the collapse replaces.
  double min_q_area = 0.2;
};

// Whether v has at least kHubValence (surface_grid.h) neighbours, found without walking
// further. RM and the angle repair neither collapse nor split an edge at a hub: a collapse
// changes and checks the hub's whole fan (N steps at a fan pole of valence N, for each of its
// N edges), and splits ring the hub with N small triangles that meet all N of its fan in the
// crossing index. ES thins a hub's fan instead (swap_edges in edge_swap.cpp), and then RM
// takes it.
bool is_hub(const Mesh& m, VertexHandle v);

// OpenMesh's is_collapse_ok (the link condition; it tags vertices, so the mesh is not const),
// and the vertices opposite h keep three neighbours, or two on a boundary: from one of valence
// 3 the collapse leaves two triangles on the same three corners, folded onto each other (a
// tetrahedron, a small component RM has worn down to four vertices, becomes such a pillow, and
// smoothing then shrinks it to a point).
bool collapse_keeps_manifold(Mesh& m, HalfedgeHandle h);

// Whether v is an inner vertex of valence 3 that may merge into a neighbour, which stays (RM,
// the angle repair): its three triangles become the one over its neighbours, and v stands off
// that triangle's plane by at most kMaxValenceThreeHeight of its longest edge. A higher v is
// a tip of the surface (a cone's apex over its three neighbours), which the merge would cut
// off; a flatter one is no farther off than the centroid of any triangle of that size on a
// surface curved alike (L^2 kappa / 6).
constexpr double kMaxValenceThreeHeight = 0.1;
bool is_removable_valence_three(const Mesh& m, VertexHandle v);

// A boundary vertex's two neighbours along the open boundary: the next and the previous.
std::pair<VertexHandle, VertexHandle> boundary_neighbours(const Mesh& m, VertexHandle v);

// How far the open boundary turns at v (radians; 0 where it runs straight on or v is not on
// it).
double boundary_bend(const Mesh& m, VertexHandle v);

// A boundary vertex where the boundary turns more than this is a corner (the scan's field of
// view, a cut): no collapse along the boundary removes it.
constexpr double kMaxBoundaryBendRad = M_PI / 3;

// Would collapsing h (from -> to, both moved to `target`) keep every surviving triangle
// around the two vertices sound?
bool collapse_keeps_geometry(const Mesh& m, HalfedgeHandle h, const Vec3& target,
                             const CollapseGuards& guards);

// Would the triangles around the merged vertex, at `target`, cross the rest of the mesh (a
// nearby sheet, a fold)? The index is left as it was.
bool collapse_crosses(const Mesh& m, HalfedgeHandle h, const Vec3& target, TriangleIndex& index);

// Moves h's end to `target`, collapses h into it and, with an index, re-registers the
// surviving triangles. Returns the kept vertex; the caller sets its state.
VertexHandle collapse_edge(Mesh& m, HalfedgeHandle h, const Vec3& target, TriangleIndex* index);

}  // namespace refine
