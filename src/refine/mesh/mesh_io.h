#pragma once
// Mesh files: OFF, OBJ, PLY (ASCII and binary), STL (ASCII and binary) and legacy VTK
// polydata in and out, VTK XML PolyData (.vtp) out, chosen by the extension. Our own parsers rather
// than OpenMesh's readers, which on Debian's 9.0 loop on a PLY without end_header, allocate 2^31
// elements on a hostile count, and silently drop bad faces. Polygons with more than three corners
// are fan-triangulated (logged as a warning).
#include <optional>
#include <string>
#include <vector>

#include "refine/mesh/mesh_space.h"
#include "refine/mesh/triangle_soup.h"

namespace refine {

class Mesh;

// Reads the file; throws IoError (cannot open) or InvalidInput (malformed: which element,
// which line or record). Structural checks (manifold, orientation) are validate_mesh's job.
// `space_tag`, if given, receives the file's SPACE= tag (see mesh_space.h); positions are
// returned as stored.
TriangleSoup read_mesh(const std::string& path,
                       std::optional<CoordinateSpace>* space_tag = nullptr);

// A per-vertex or per-triangle scalar array for the formats that carry them.
struct NamedArray {
  std::string name;
  std::vector<double> values;
};

struct MeshWriteOptions {
  bool binary = false;  // PLY and STL: binary little-endian instead of ASCII
  // The mesh is in LPS; it is written in this space, and every format is tagged with it the
  // way 3D Slicer tags its files (PLY/OBJ/OFF comment, STL header, VTK header line, VTP
  // field data).
  CoordinateSpace space = CoordinateSpace::LPS;
  // .vtk and .vtp: point and cell data; .ply: float vertex and face properties, the first
  // of each also as `quality` (MeshLab colours by it). Other formats ignore them.
  std::vector<NamedArray> vertex_arrays, triangle_arrays;
};

// Writes atomically (temporary file + rename); the format follows the extension.
void write_mesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options = {});
void write_mesh(const TriangleSoup& mesh, const std::string& path,
                const MeshWriteOptions& options = {});

}  // namespace refine
