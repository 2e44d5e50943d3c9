#pragma once
// Cutting handles thinner than the mesh can hold. A loop of three edges that is not a
// triangle runs around a tube: no collapse may shorten its edges (OpenMesh's link condition)
// and no swap may remove them, so the triangles along a thin tube stay needles whatever RM, ES
// and S do (ch2's decimated flying-edges surface: every triangle under 20 degrees lay on such
// loops of 2-25 mm). As in Guskov and Wood's topological noise removal (2001), a handle's tube
// is cut along the loop and each side is closed by a triangle: genus - 1, the Euler
// characteristic + 2, and the mesh counts the cuts (Mesh::handles_cut) so that the final
// topology check knows what to expect. A loop that parts the surface (a neck between two
// parts, the stub a cut leaves, the ring of a vertex of valence 3) is left alone: cutting it
// would set a piece of the object adrift.
#include <array>
#include <utility>
#include <vector>

namespace refine {

class Mesh;
class TriangleIndex;

// The loops of three edges that are not a triangle, each with no boundary edge, of perimeter
// under `max_perimeter_mm`, shortest first (corners as vertex numbers); handles or not. With
// `at`, only the loops with a corner v where (*at)[v] is set.
std::vector<std::array<int, 3>> thin_handle_loops(const Mesh& mesh, double max_perimeter_mm,
                                                  const std::vector<char>* at = nullptr);

// Where to cut: the corners of the triangles whose smallest angle is under `deg` (the needles
// a plateau leaves), or the vertices within `rings` edges of the boundary (a hole whose
// patches the handles around it block).
std::vector<char> corners_of_triangles_under(const Mesh& mesh, double deg);
std::vector<char> vertices_near_boundary(const Mesh& mesh, int rings);

// Would cut_thin_handles cut one of those loops (a handle whose cut crosses nothing)?
bool has_thin_handle_to_cut(const Mesh& mesh, double max_perimeter_mm,
                            const std::vector<char>* at = nullptr);

struct HandleCutStats {
  int cut = 0;               // genus - 1 each
  int not_handles = 0;       // loops that part the surface (a neck, the ring of a valence-3 vertex)
  int refused_crossing = 0;  // not cut: the two sides, moved apart, would cross the mesh
  int refused_shape = 0;     // not cut: the sides do not lie apart, or a hub or scan cap corner
  std::vector<std::pair<int, int>> copies;  // (the new vertex, the loop vertex it copies)
};

// Cuts the thin handle loops (see thin_handle_loops): the loop's vertices are doubled, each
// copy moved a fifth of the way towards its side's neighbours (the sides must not touch), and
// each side is closed by one triangle. With an index, a cut whose triangles would cross the
// mesh is not made, and the index follows the cuts made.
HandleCutStats cut_thin_handles(Mesh& mesh, double max_perimeter_mm, TriangleIndex* index,
                                const std::vector<char>* at = nullptr);

}  // namespace refine
