#pragma once
// The SlicerExecutionModel description that makes refine-mesh a 3D Slicer CLI module
// without linking Slicer: `refine-mesh --xml`.
#include <string>

namespace refine {

std::string slicer_module_xml();

}  // namespace refine
