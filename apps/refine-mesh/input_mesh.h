#pragma once
// The initial mesh of a run: read from MESH and checked, or built from the scan
// (--init-threshold, --init-labels).
#include <optional>
#include <string>

#include "refine/mesh/hole_zipping.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_repair.h"
#include "refine/protocol/mesh_from_scan.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

struct InputMesh {
  Mesh mesh;
  std::string name;                  // the file, or how it was made
  bool from_scan = false;            // built here: remeshing and tangential smoothing by default
  double default_edge_mm = 0;        // for --remesh without --edge-length
  RepairStats repair;                // what the repair stage changed (nothing with --strict)
  int input_self_intersections = 0;  // crossing triangle pairs of MESH (after the repair)
  int self_intersections = 0;  // of the mesh as it starts (after untangling, excision, zipping)
  int untangled_vertices = 0;  // vertices untangling moved
  int after_untangling = 0;    // crossing pairs untangling left
  int excised_triangles = 0;   // cut out around those, the holes filled again
  int handles_cut_with_crossings = 0;  // of the excision: handles the mesh crossed itself through
  HoleZipStats zipped;                 // the holes left open that were slits (hole_zipping.h)
  int beyond_capture = 0;              // vertices more than D outside the grid: they stay in place
  std::optional<ScanMeshStats> scan;   // how it was built from the scan (--init-*)
};

InputMesh load_input_mesh(const RunConfig& config, const Volume& volume);

}  // namespace refine
