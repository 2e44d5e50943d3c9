#pragma once
// The parts of hole_filling.cpp: how one polygon of a hole is triangulated, refined and faired
// (hole_patch.cpp), how a cap is laid on the scan's border (scan_cap.cpp), how a hole no patch
// fits is widened (hole_widening.cpp), and the loops of boundary edges (boundary_loops.cpp).
// Not an interface for other modules.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <unordered_map>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {
class Volume;
}

namespace refine::hole_detail {

// What closes one hole. Vertex ids: >= 0 a vertex of the mesh, < 0 the patch's own new
// vertex -1 - id.
struct Patch {
  std::vector<Vec3> new_positions;
  std::vector<Triangle> triangles;
  const Vec3& at(int id, const std::vector<Vec3>& mesh) const {
    return id >= 0 ? mesh[id] : new_positions[-1 - id];
  }
  int add(const Vec3& p) {
    new_positions.push_back(p);
    return -static_cast<int>(new_positions.size());
  }
};

// A polygon to fill: its corners (patch ids) in the order the new triangles take them, their
// positions, and per side s = (corner s, corner s + 1) the unit normal of the mesh triangle
// beyond it (zero for a side with none: a chord, a cap's seam).
struct Polygon {
  std::vector<int> corners;
  std::vector<Vec3> at;
  std::vector<Vec3> side_normal;
  // True where two corners are joined by an edge of the mesh already (a loop that runs on both
  // sides of a strip one triangle wide): the triangulation does not join them again.
  std::function<bool(int, int)> joined;
  // Where the polygon lies in a plane (a cap): its corners there. The triangulation then uses
  // only diagonals inside the polygon and triangles that wind as the polygon does.
  std::vector<std::array<double, 2>> flat;
};

// Triangulates `p` by least dihedral angle, then least area (Liepa 2003), splits its inner
// edges down to 4/3 of `target_mm` with Delaunay flips, and fairs the new vertices (each at
// the mean of its neighbours, the corners fixed); `target_mm` 0: the triangulation only. The
// new vertices are at most four per corner (at least 2000 are allowed): the edges grow where
// the target would need more. Adds the triangles and new vertices to `patch` (nothing where no
// triangulation exists); returns the ids of the new vertices.
std::vector<int> fill_polygon(const Polygon& p, double target_mm, Patch& patch);

// A cap for loops (polygons of mesh vertices, corners in the patch's order) that lie along the
// box of the scan's voxel centres, where the scan cuts the object: `outer` and the loops of
// `holes` inside it on the same face of the box (an airway the same cut crosses). A polygon
// per face of the box the outer loop runs on, joined along the box's edges, the holes joined
// to it, the new vertices in the faces' planes. False (and `patch` untouched) where the loops
// are not of that shape: the outer loop leaves its main face for the opposite one, a run off it
// spans two faces, or a hole cannot be joined.
// The cap lies `offset_voxels` beyond the centres of the border voxels; `shape`: joined to the
// outer loop, the holes' loops or both by a strip of triangles normal to the faces, and
// whether the loops' needles are closed first by their own triangles (scan_cap.cpp says when
// each fits; with `clip_needles`, false where the loops have no needle to close).
struct CapShape {
  bool outer_collar = true, hole_collar = true, clip_needles = false;
};
bool cap_on_scan_border(const Polygon& outer, const std::vector<Polygon>& holes,
                        const Volume& volume, double target_mm, double offset_voxels,
                        CapShape shape, Patch& patch);

// The loops at the scan's border grouped into caps: each group an outer loop's index, then
// those of the loops inside it on the same face of the box.
std::vector<std::vector<int>> group_cap_loops(const std::vector<Polygon>& loops,
                                              const Volume& volume);

Vec3 unit_normal(const Vec3& a, const Vec3& b, const Vec3& c);

// Per boundary edge a -> b (keyed by a: a manifold vertex starts at most one), b and the third
// corner of its triangle (boundary_loops.cpp).
struct BoundaryEdges {
  std::unordered_map<int, int> next, third;
};
BoundaryEdges boundary_edges(const TriangleSoup& mesh);
// The loops, each in the order of its triangles' edges, in a fixed order.
std::vector<std::vector<int>> loops_of(const BoundaryEdges& edges);

// Which triangles meet at a vertex, and which triangle runs a directed edge: what widening a
// hole looks up around it.
struct TriangleAdjacency {
  explicit TriangleAdjacency(const TriangleSoup& mesh);
  std::vector<std::vector<int>> at_vertex;
  std::unordered_map<std::uint64_t, int> along;  // directed_key(a, b) -> the triangle with a -> b
  int triangle_along(int a, int b) const;        // -1 where none
};

// A hole grown by the triangles around it: they are replaced, with the hole, by the patch of
// the wider loop.
struct WidenedHole {
  std::vector<int> replaced;  // triangle numbers, ascending
  // The wider loop as boundary_loops gives one (each vertex's boundary edge to the next), and
  // per vertex of it the third corner of the triangle that keeps its edge to the next.
  std::vector<int> loop;
  std::unordered_map<int, int> third;
  std::vector<int> holes;  // the holes the band takes in (the hole itself, and neighbours)
};

// The holes of the mesh as widening sees them, by hole number.
struct HoleMap {
  std::vector<int> at_vertex;             // the hole a vertex lies on, or -1
  std::vector<std::vector<int>> corners;  // each hole's vertices
  std::vector<char> closed;               // a band may not take the hole in (a cap closes it)
  std::vector<char> gone;                 // by triangle: in the band of a widened hole
};

// The triangles within `rings` rings of `hole` (those with a corner on it, then those with a
// corner on them, ...), with every other hole they reach taken in whole (the fans of its
// corners), where they form a band around it: none `gone`, no hole `closed`, its rim a simple
// loop (one rim edge from each rim vertex), a disk with the holes cut out (Euler
// characteristic 1 - holes). The band is one piece by construction (fans of vertices joined by
// edges, on a manifold; a contact at a vertex only would put two rim edges there), so the
// Euler characteristic says it has no handle. Filling the rim then closes the holes with the
// topology of filling each. Nothing where they do not.
std::optional<WidenedHole> widen_hole(const TriangleSoup& mesh, const TriangleAdjacency& adjacency,
                                      const HoleMap& holes, int hole, int rings);

// Drops the triangles `gone` says (by number) and the corners of theirs that no other
// triangle uses, renumbering the rest in order (`cap_vertices` too); returns how many vertices
// went.
int drop_replaced(TriangleSoup& mesh, const std::vector<char>& gone,
                  std::vector<int>& cap_vertices);

}  // namespace refine::hole_detail
