#pragma once
// Pictures a reviewer looks at: the q_area histogram before and after, and the mesh's contour
// drawn over three orthogonal slices of the volume (axial, coronal, sagittal through the
// mesh's centre), as SVG files with the slice embedded as a PNG.
#include <array>
#include <string>
#include <vector>

#include "refine/mesh/mesh.h"
#include "refine/quality/quality.h"
#include "refine/volume/volume.h"

namespace refine {

struct ContourSegment {
  Vec3 a, b;  // world mm, on the slice plane
};

// Where the mesh cuts the plane through `point` with normal along world axis `axis`.
std::vector<ContourSegment> mesh_contour(const Mesh& mesh, int axis, double position_mm);

// Writes q_area_histogram.svg, axial.svg, coronal.svg and sagittal.svg into `directory`
// (created if missing), atomically. The SVGs map pixels to world mm in a `data-world`
// attribute so that tools (and the tests) can go back to physical space.
void write_qc_pictures(const std::string& directory, const Volume& volume, const Mesh& mesh,
                       const MeshQuality& before, const MeshQuality& after);

}  // namespace refine
