#pragma once
// The VTK formats ParaView and 3D Slicer open: legacy polydata (.vtk; ASCII, or binary where an
// array holds NaN, which VTK's ASCII reader cannot read) and VTK XML PolyData (.vtp, ASCII),
// both with point and cell data arrays and Slicer's SPACE tag.
#include <ostream>

#include "refine/mesh/mesh_io.h"

namespace refine {

// Does any value of the arrays read as NaN or infinity? ASCII readers (VTK's legacy one,
// CGAL's and others' PLY) stop at "nan": such files are written binary.
bool any_non_finite(const std::vector<NamedArray>& arrays);

void write_vtk_legacy(std::ostream& out, const TriangleSoup& mesh, const MeshWriteOptions& options,
                      const char* space);
void write_vtk_xml(std::ostream& out, const TriangleSoup& mesh, const MeshWriteOptions& options,
                   const char* space);

}  // namespace refine
