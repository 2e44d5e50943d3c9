#pragma once
// The man page of refine-mesh, generated from the option table: `refine-mesh --man`, run by
// the build to make the installed refine-mesh.1.
#include <string>

namespace refine {

std::string man_page();

}  // namespace refine
