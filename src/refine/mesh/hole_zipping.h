#pragma once
// Holes that are slits. Decimation and the repair's splitting of non-manifold spots leave
// boundary loops that run back along themselves: a slit, the rim's two sides a fraction of an
// edge apart. No patch closes one (any triangle across it lies on the mesh next to it), and
// hole filling counted them open (VTK's flying edges of ch2 at 40, decimated to 2000
// vertices: 7 loops left open).
//
// Zipping welds two boundary vertices that lie closer together than a third of their
// shortest boundary edge, at their midpoint, when that leaves a consistently oriented
// 2-manifold, turns no triangle over and makes no new crossing: the boundary edges on
// either side of the weld that now run opposite ways become one inner edge. Closest pairs
// first, until no pair is left; the loops that remain are for hole filling. Since the welded
// vertex must keep a single fan, a zip starts at a slit's tip (the two vertices one edge away
// from a common neighbour on the same loop) and runs along it: the topology stays as it was.
// Two loops facing each other across a gap (a neck cut through) are not joined; that would
// take a bridge of new triangles. A vertex with a flag set (a scan cap's) is never welded.
#include <optional>
#include <vector>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

struct HoleZipStats {
  int welds = 0;             // pairs of boundary vertices welded
  int closed_edges = 0;      // boundary edges that became inner ones
  int refused_crossing = 0;  // welds not made because triangles would cross
};

// `mesh` must be a consistently oriented 2-manifold (repair_mesh's). The welded vertices are
// removed and the others renumbered in order, `flags` (one per vertex) with them.
HoleZipStats zip_slits(TriangleSoup& mesh, std::vector<char>* flags = nullptr);

struct OpenHoleZipStats {
  HoleZipStats zipped;
  HoleFillStats filled;  // the loops left after the zips, filled as the repair fills them
  int loops_before = 0, loops_after = 0;
  int crossings_after = 0;      // crossing triangle pairs of the result
  int reversed_components = 0;  // closed by the zips and patches, turned to face outward
};

// For the holes the repair left open: zips their slits, then fills what is left of them
// (mesh_repair.h's hole filling, which orients the components it closes outward), the scan
// caps made before kept as they are (`on_cap`, one per vertex, updated with the mesh). Returns
// nothing, the mesh unchanged, where no slit was zipped or the result would cross itself more
// than `crossings_before` pairs.
std::optional<OpenHoleZipStats> zip_open_holes(TriangleSoup& mesh, std::vector<char>& on_cap,
                                               const HoleFillParams& fill, int crossings_before);

}  // namespace refine
