#pragma once
// A slice of the volume with the mesh's contour drawn over it, as an HTML figure: the slice is an
// inline PNG at one pixel per smallest voxel spacing (nearest-neighbour, shown scaled to at least
// 512 px on the long side with pixelated rendering), under an SVG with the contour, an optional
// marker and a scale bar in mm. The SVG's data-world attribute maps its (display) pixels back
// to world millimetres: world[u] = u0 + x * pixel, world[v] = v0 + v_sign * y * pixel.
#include <optional>
#include <string>
#include <vector>

#include "refine/mesh/triangle_soup.h"
#include "refine/volume/volume.h"

namespace refine {

struct ContourSegment {
  Vec3 a, b;  // world mm, on the slice plane
};

// Where the mesh cuts the plane at `position_mm` normal to world axis `axis`.
std::vector<ContourSegment> mesh_contour(const TriangleSoup& mesh, int axis, double position_mm);

// The grey values mapped to black and white.
struct IntensityWindow {
  double lo = 0, hi = 1;
};

// From the intensities near the surface (along each vertex normal, up to 3 voxel lengths
// either side): the 1st to 99th percentile, so that the edge's two sides span the grey range.
IntensityWindow window_near_surface(const Volume& volume, const TriangleSoup& mesh);

struct SliceRequest {
  const char* name = "axial";  // axial, coronal or sagittal: fixes the plane's axes
  double position_mm = 0;      // along the plane's normal axis
  // Shown region: centre and half-width (mm) in the plane; a half-width of 0 shows the whole
  // volume.
  Vec3 centre;
  double half_width_mm = 0;
  std::optional<Vec3> marker;  // drawn as a circle (the worst-fitting vertex)
  std::string id;              // the figure's HTML id
  std::string caption;
};

// The world axis normal to the named plane (axial 2, coronal 1, sagittal 0).
int slice_axis(const char* name);

std::string slice_figure(const Volume& volume, const TriangleSoup& mesh,
                         const SliceRequest& request, const IntensityWindow& window);

}  // namespace refine
