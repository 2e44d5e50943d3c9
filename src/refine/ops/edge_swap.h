#pragma once
// ES: valence-driven edge swapping with the relaxation index of METHOD.md section 2. Each
// interior edge with its two triangles is a quad; with d1..d4 the valences of its corners,
// R = sum (d_k - ideal_k)^2, and the edge is swapped when that lowers R. The ideal valence is
// 6 inside and 4 on the boundary of an open mesh (a regular triangulation's boundary
// vertex). The legality check is kept apart from the swap (OpenMesh's is_flip_ok pattern).
// With a smallest-angle target, the angles of the pair decide too (see min_angle_deg).

namespace refine {

class Mesh;

struct EdgeSwapParams {
  int max_passes = 20;  // full sweeps over the edges; stops early when a sweep swaps nothing
  // A swap must not turn either new triangle by more than this from the old pair's normals:
  // it rejects swaps across creases that would fold the surface (degrees, 0-90).
  double max_normal_change_deg = 60;
  // A swap whose new triangles would cross another part of the mesh (a fold, a nearby sheet)
  // is not made.
  bool prevent_crossings = true;
  // With a smallest-angle target (degrees, 0: none), a quad whose triangles have an angle
  // below it is also swapped when that raises their smallest angle, whatever the valences;
  // and a valence swap may not push the pair's smallest angle below the target (or below
  // what it was), so that the two rules never undo each other.
  double min_angle_deg = 0;
};

struct EdgeSwapStats {
  int swaps = 0;
  int refused_crossing = 0;  // swaps not made because a new triangle would cross the mesh
  int for_angle = 0;         // of the swaps, those the valence rule alone would not have made
  long long relaxation_before = 0, relaxation_after = 0;  // sum over vertices (d - ideal)^2
  int passes = 0;
};

EdgeSwapStats swap_edges(Mesh& mesh, const EdgeSwapParams& params = {});

// Sum over vertices of (valence - ideal)^2, the quantity ES lowers.
long long total_relaxation_index(const Mesh& mesh);

}  // namespace refine
