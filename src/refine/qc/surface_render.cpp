#include "refine/qc/surface_render.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace refine {

const std::vector<SurfaceView>& standard_views() {
  static const std::vector<SurfaceView> views = {
      {"anterior", {0, 1, 0}, {0, 0, 1}},
      {"left", {-1, 0, 0}, {0, 0, 1}},
      {"superior", {0, 0, -1}, {0, -1, 0}},
  };
  return views;
}

SurfaceRaster rasterize_surface(const TriangleSoup& mesh, const SurfaceView& view, int size) {
  const Vec3 right = cross(view.forward, view.up);
  std::vector<Vec3> screen(mesh.positions.size());  // x right, y up, z depth (towards forward)
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3& p = mesh.positions[v];
    screen[v] = {dot(p, right), dot(p, view.up), dot(p, view.forward)};
    for (int a = 0; a < 2; ++a)
      lo[a] = std::min(lo[a], screen[v][a]), hi[a] = std::max(hi[a], screen[v][a]);
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], 1e-12});
  const double scale = (size - 4) / extent;  // a two-pixel margin
  SurfaceRaster r;
  r.width = std::max(1, static_cast<int>(std::ceil((hi[0] - lo[0]) * scale)) + 4);
  r.height = std::max(1, static_cast<int>(std::ceil((hi[1] - lo[1]) * scale)) + 4);
  const std::size_t pixels = std::size_t(r.width) * r.height;
  r.face.assign(pixels, -1);
  r.weights.assign(pixels, {0, 0, 0});
  r.shade.assign(pixels, 0);
  std::vector<double> depth(pixels, std::numeric_limits<double>::infinity());
  for (auto& s : screen) s = {(s[0] - lo[0]) * scale + 2, (hi[1] - s[1]) * scale + 2, s[2]};
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Vec3 &a = screen[t[0]], &b = screen[t[1]], &c = screen[t[2]];
    const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if (area == 0) continue;
    float shade = -1;  // computed once the triangle shows in a pixel: most are sub-pixel
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({a[0], b[0], c[0]}))));
    const int x1 = std::min(r.width - 1, static_cast<int>(std::ceil(std::max({a[0], b[0], c[0]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({a[1], b[1], c[1]}))));
    const int y1 =
        std::min(r.height - 1, static_cast<int>(std::ceil(std::max({a[1], b[1], c[1]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        // Barycentric weights by signed sub-areas; inside when all share the sign of `area`.
        const double wa = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
        const double wb = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
        const double wc = 1 - wa - wb;
        if (wa < 0 || wb < 0 || wc < 0) continue;
        const double z = wa * a[2] + wb * b[2] + wc * c[2];
        const std::size_t i = std::size_t(y) * r.width + x;
        if (z >= depth[i]) continue;
        depth[i] = z;
        r.face[i] = static_cast<int>(f);
        r.weights[i] = {float(wa), float(wb), float(wc)};
        if (shade < 0) {
          const Vec3 n = normalized(cross(mesh.positions[t[1]] - mesh.positions[t[0]],
                                          mesh.positions[t[2]] - mesh.positions[t[0]]));
          shade = static_cast<float>(0.35 + 0.65 * std::abs(dot(n, view.forward)));
        }
        r.shade[i] = shade;
      }
  }
  return r;
}

std::vector<std::uint8_t> colour_surface(const SurfaceRaster& raster, const TriangleSoup& mesh,
                                         const SurfaceColouring& colouring) {
  std::vector<std::uint8_t> rgb(std::size_t(raster.width) * raster.height * 3, 255);
  const double span = colouring.hi > colouring.lo ? colouring.hi - colouring.lo : 1;
  for (std::size_t i = 0; i < raster.face.size(); ++i) {
    const int f = raster.face[i];
    if (f < 0) continue;
    double value = NAN;
    if (colouring.triangle_values) {
      value = (*colouring.triangle_values)[f];
    } else if (colouring.vertex_values) {
      value = 0;
      for (int k = 0; k < 3; ++k)
        value += raster.weights[i][k] * (*colouring.vertex_values)[mesh.triangles[f][k]];
    }
    const Rgb c = colour_of(colouring.map, (value - colouring.lo) / span);
    for (int k = 0; k < 3; ++k)
      rgb[i * 3 + k] = static_cast<std::uint8_t>(std::lround(c[k] * raster.shade[i]));
  }
  return rgb;
}

}  // namespace refine
