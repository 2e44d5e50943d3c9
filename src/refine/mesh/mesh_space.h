#pragma once
// Coordinate systems of mesh files. Our world is LPS (ITK's physical space). 3D Slicer tags
// the files it writes with SPACE=LPS or SPACE=RAS in the header; ITK-SNAP and FreeSurfer write
// RAS without a tag. RAS and LPS differ by the sign of the first two axes (a rotation by 180
// degrees about the third, so orientation and handedness are kept).
#include <optional>
#include <string>

#include "refine/mesh/triangle_soup.h"

namespace refine {

enum class CoordinateSpace { LPS, RAS };

const char* space_name(CoordinateSpace s);

// The SPACE= tag in a mesh file's header region (PLY comments before end_header, leading
// '#' comment lines of OBJ and OFF, the STL header, the second line of legacy VTK), if any.
std::optional<CoordinateSpace> find_space_tag(const std::string& file_text, const std::string& ext);

// Converts positions between the two spaces (no-op when equal).
void convert_space(std::vector<Vec3>& positions, CoordinateSpace from, CoordinateSpace to);

}  // namespace refine
