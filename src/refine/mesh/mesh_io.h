#pragma once
// Mesh files: OFF, OBJ, PLY (ASCII and binary) and STL (ASCII and binary), chosen by the
// extension. Our own parsers rather than OpenMesh's readers, which on Debian's 9.0 loop on a
// PLY without end_header, allocate 2^31 elements on a hostile count, and silently drop bad
// faces. Polygons with more than three corners are fan-triangulated (logged as a warning).
#include <string>

#include "refine/mesh/mesh.h"

namespace refine {

// Reads the file; throws IoError (cannot open) or InvalidInput (malformed: which element,
// which line or record). Structural checks (manifold, orientation) are validate_mesh's job.
Mesh read_mesh(const std::string& path);

struct MeshWriteOptions {
  bool binary = false;  // PLY and STL: binary little-endian instead of ASCII
};

// Writes atomically (temporary file + rename); the format follows the extension.
void write_mesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options = {});

}  // namespace refine
