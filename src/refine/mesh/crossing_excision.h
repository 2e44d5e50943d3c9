#pragma once
// The crossings untangling cannot remove (sheets the repair split apart at a non-manifold
// edge, a tenth of an edge apart; folds no vertex move undoes): the triangles of each crossing
// pair and those sharing a vertex with them are cut out and the holes filled again (hole_filling.h,
// whose patches never cross the mesh), as mesh-repair tools do (MeshFix, CGAL's PMP). The result is
// kept only if it crosses itself less, every hole of the cut is closed (or grows a hole that
// was open before and stays so), no more loops are open, the components are the same, the genus
// the same (or less by the handles allowed, below), every component keeps more than half of its
// triangles, and the repair changed nothing else (no weld, flip or dropped piece); else the mesh
// is as it was. Where the cut of all of them fails those checks, each place (a cluster of pairs
// sharing corners) is cut on its own, in turn (its crossing triangles alone first, then with
// rings), and kept where it passes them: one fold no patch closes then leaves the others cut.
// Such a cut may take one handle where `may_cut_handles` (the mesh crosses itself through a
// thin handle: decimation pushed its two sides through each other), counted.
//
// All that comes after the local cuts of disk_excision.h, which run first and take what they
// can place by place without repairing the whole mesh (0-4 rings, up to three quarters of a
// component whose own place it is, a handle per place where `may_cut_handles`); the rules
// above then judge what those leave, against the mesh as they left it.
#include <vector>

#include "refine/mesh/disk_excision.h"
#include "refine/mesh/hole_filling.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

struct ExcisionStats {
  int before = 0, after = 0;  // crossing triangle pairs
  int removed_triangles = 0, added_triangles = 0;
  int open_loops = 0;   // boundary loops of the result (when applied)
  int holes_grown = 0;  // holes open before that the cut made larger (left open still)
  int handles_cut = 0;  // the genus the cuts took (may_cut_handles)
  bool applied = false;
  DiskExcisionStats disks;  // the local cuts, tried first
};

// `mesh`: a consistently oriented 2-manifold; `on_cap`: per vertex, whether it is on a scan
// cap, updated with the mesh (new cap vertices included). The repair (mesh_repair.h) splits a
// vertex the cut leaves joining two fans and fills the holes; vertices keep their places, and
// those no triangle uses any more are dropped.
ExcisionStats excise_crossings(TriangleSoup& mesh, std::vector<char>& on_cap,
                               const HoleFillParams& fill, bool may_cut_handles = false);

}  // namespace refine
