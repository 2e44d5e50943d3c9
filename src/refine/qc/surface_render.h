#pragma once
// Pictures of the surface itself: an orthographic software renderer (z-buffer, one light at the
// viewer) that shows the mesh from the front, the left and above, coloured per vertex (edge
// fit) or per triangle (q_area). No GPU, no X server.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "refine/mesh/triangle_soup.h"
#include "refine/qc/colour_map.h"

namespace refine {

struct SurfaceView {
  const char* name;
  Vec3 forward, up;  // world (LPS) directions: the viewer looks along `forward`
};
// Anterior (looking posterior), left (looking right) and superior (looking down).
const std::vector<SurfaceView>& standard_views();

// Which triangle each pixel shows, with its barycentric weights and shading; -1: background.
struct SurfaceRaster {
  int width = 0, height = 0;
  std::vector<int> face;
  std::vector<std::array<float, 3>> weights;
  std::vector<float> shade;  // 0.35 to 1: how squarely the triangle faces the viewer
};

// The mesh seen along `view`, fitted into `size` x `size` pixels (aspect kept).
SurfaceRaster rasterize_surface(const TriangleSoup& mesh, const SurfaceView& view, int size);

// What colours a raster: per-vertex values (interpolated) or per-triangle values, mapped
// from [lo, hi] onto `map`. NaN values are grey.
struct SurfaceColouring {
  const std::vector<double>* vertex_values = nullptr;
  const std::vector<double>* triangle_values = nullptr;
  ColourMap map = ColourMap::Sequential;
  double lo = 0, hi = 1;
};

// RGB bytes (width * height * 3), white background.
std::vector<std::uint8_t> colour_surface(const SurfaceRaster& raster, const TriangleSoup& mesh,
                                         const SurfaceColouring& colouring);

}  // namespace refine
