#pragma once
// The initial mesh of a run: read from MESH and checked, or built from the scan
// (--init-threshold, --init-labels).
#include <string>

#include "refine/mesh/mesh.h"
#include "refine/volume/volume.h"
#include "run_config.h"

namespace refine {

struct InputMesh {
  Mesh mesh;
  std::string name;            // the file, or how it was made
  bool from_scan = false;      // built here: remeshing and tangential smoothing by default
  double default_edge_mm = 0;  // for --remesh without --edge-length
};

InputMesh load_input_mesh(const RunConfig& config, const Volume& volume);

}  // namespace refine
