#pragma once
// Meshes as real tools write them (marching cubes with or without smoothing, clinical
// viewers, STL exports): coincident vertices, zero-area and duplicate triangles, edges on
// three or more triangles, vertices joining several fans, triangles the wrong way round,
// specks of a few triangles. repair_mesh turns such a triangle soup into a consistently
// oriented 2-manifold mesh (open where the input was open, unless its holes are filled),
// counting every change. Closed
// components face away from the solid: outward, and into a cavity for a cavity's wall.
#include <string>

#include "refine/mesh/hole_filling.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

struct RepairParams {
  // Components with fewer triangles are dropped (the largest is always kept): marching cubes
  // leaves specks of 2-30 triangles around single noisy voxels.
  int min_component_triangles = 50;
  // Vertices closer than this fraction of the bounding-box diagonal are one vertex.
  double merge_tolerance = 1e-7;
  // Close every boundary loop (hole_filling.h; caps where the scan cuts the object, as
  // `holes` says). Off: open meshes stay open.
  bool fill_holes = false;
  HoleFillParams holes;
};

struct RepairStats {
  int merged_vertices = 0;       // coincident vertices welded into others
  int collapsed_degenerate = 0;  // zero-area triangles removed by collapsing their short edge
  int dropped_repeated = 0;      // triangles naming one vertex twice (after welding)
  int dropped_duplicates = 0;    // triangles over the same three vertices as another
  int split_vertices = 0;        // new vertices made where a vertex joined several fans
  int flipped_triangles = 0;     // turned to agree with their component's orientation
  int reversed_components = 0;   // closed components turned outward (positive volume)
  int dropped_components = 0;    // components under min_component_triangles
  int dropped_component_triangles = 0;
  int dropped_unreferenced = 0;  // vertices no triangle uses
  HoleFillStats holes;           // with fill_holes
  bool changed() const;
  std::string summary() const;  // one line for the log, naming every non-zero count
};

// Throws InvalidInput naming `source` for what cannot be repaired: non-finite coordinates,
// bad indices, a non-orientable component (a Moebius strip), nothing left.
RepairStats repair_mesh(TriangleSoup& mesh, const RepairParams& params, const std::string& source);

}  // namespace refine
