#pragma once
// The crossing pairs of a large mesh cut out place by place without repairing the whole mesh
// each time (crossing_excision.h's tries do; on a Slicer-smoothed brain surface of 582k
// triangles that allowed six tries for its hundreds of places). A place's cut (its crossing
// triangles and `rings` rings of triangles around them) is taken only where it is a set of
// disks: each edge-connected piece with one simple rim loop and Euler characteristic 1, no
// triangle of it on an open edge or at a scan cap (the hole filler lays caps in the scan's
// border planes). Each rim loop is then filled by
// a patch (hole_patch.h) that crosses nothing and runs no edge of the mesh: a disk replaced by
// a disk, so the surface stays the same surface (components, genus, holes) by construction,
// and the checks are local (but one: a handle's band, below). One index of the mesh's triangles
// (triangle_index.h) serves every try; triangles keep their numbers until the end.
#include <utility>
#include <vector>

#include "refine/mesh/triangle_soup.h"

namespace refine {

struct DiskExcisionStats {
  int places = 0;  // places (clusters of crossing pairs) with a pair left when their turn came
  int cut = 0;     // of them, cut out and filled
  int removed_triangles = 0, added_triangles = 0;
  // Why the widest cut of a place not cut was refused (its last try): too large a part of
  // the mesh or of its component, at a hole or a scan cap, its rim touching itself, a piece no
  // disk, no patch that closes the rim, every patch crossing the mesh.
  int too_large = 0, at_hole = 0, rim_not_simple = 0, not_disks = 0, no_patch = 0, crossing = 0;
  int pairs_cut_alone = 0;  // of the places not cut, pairs then cut on their own
  int handles_cut = 0;      // places cut with a band around a tube (may_cut_handles)
};

// `mesh`: a consistently oriented 2-manifold; `on_cap`: per vertex (new vertices are not on a
// cap, those only cut triangles used are dropped with their flags). `places`: the crossing
// pairs grouped by place, triangle numbers of `mesh`. Each place is tried with 0, 1, ...
// `max_rings` rings until a cut passes, then each pair left on its own; vertices keep their
// places. With `may_cut_handles` a place's cut may also be a band around a tube whose ends
// the rest of the mesh joins (a handle the mesh crosses itself through: genus - 1, counted).
DiskExcisionStats excise_crossing_disks(TriangleSoup& mesh, std::vector<char>& on_cap,
                                        const std::vector<std::vector<std::pair<int, int>>>& places,
                                        int max_rings, bool may_cut_handles);

}  // namespace refine
