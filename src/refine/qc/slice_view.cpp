#include "refine/qc/slice_view.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "refine/mesh/mesh_checks.h"
#include "refine/qc/html.h"
#include "refine/qc/png.h"

namespace refine {
namespace {

struct Plane {
  const char* name;
  int axis, u, v;
  bool v_up;  // coronal and sagittal: superior at the top
};
// LPS: axial seen from the feet (patient's right on the left), the others from the front
// and from the patient's left, as radiology shows them.
constexpr Plane kPlanes[3] = {
    {"axial", 2, 0, 1, false}, {"coronal", 1, 0, 2, true}, {"sagittal", 0, 1, 2, true}};

const Plane& plane_named(const char* name) {
  for (const Plane& p : kPlanes)
    if (std::strcmp(p.name, name) == 0) return p;
  throw std::invalid_argument(std::string("no slice plane named ") + name);
}

double nearest_voxel(const Volume& v, const Vec3& world) {
  const Vec3 idx = v.world_to_index(world);
  const auto& n = v.size();
  int i[3];
  for (int a = 0; a < 3; ++a) {
    i[a] = static_cast<int>(std::lround(idx[a]));
    if (!(i[a] >= 0 && i[a] < n[a])) return NAN;
  }
  return v.at(i[0], i[1], i[2]);
}

// A round length (1, 2 or 5 times a power of ten) near a fifth of `extent_mm`.
double scale_bar_mm(double extent_mm) {
  const double target = extent_mm / 5;
  const double p = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= target) return m * p;
  return p;
}

}  // namespace

int slice_axis(const char* name) {
  return plane_named(name).axis;
}

std::vector<ContourSegment> mesh_contour(const TriangleSoup& mesh, int axis, double position) {
  std::vector<ContourSegment> out;
  for (const auto& t : mesh.triangles) {
    Vec3 cut[2];
    int k = 0;
    for (int e = 0; e < 3 && k < 2; ++e) {
      const Vec3 &p = mesh.positions[t[e]], &q = mesh.positions[t[(e + 1) % 3]];
      const double dp = p[axis] - position, dq = q[axis] - position;
      if ((dp < 0) == (dq < 0)) continue;  // a vertex exactly on the plane counts as above
      cut[k++] = p + (q - p) * (dp / (dp - dq));
    }
    if (k == 2) out.push_back({cut[0], cut[1]});
  }
  return out;
}

IntensityWindow window_near_surface(const Volume& volume, const TriangleSoup& mesh) {
  const std::vector<Vec3> normals = vertex_normals(mesh);
  const std::size_t n = mesh.positions.size(), used = std::min<std::size_t>(n, 20000);
  const double step = volume.max_spacing();
  std::vector<double> values;
  values.reserve(used * 7);
  for (std::size_t i = 0; i < used; ++i) {
    const std::size_t v = i * n / used;
    for (int k = -3; k <= 3; ++k) {
      const double s = nearest_voxel(volume, mesh.positions[v] + normals[v] * (k * step));
      if (std::isfinite(s)) values.push_back(s);
    }
  }
  if (values.empty()) return {};
  auto quantile = [&](double q) {
    auto at = values.begin() + static_cast<std::ptrdiff_t>(q * double(values.size() - 1));
    std::nth_element(values.begin(), at, values.end());
    return *at;
  };
  IntensityWindow w{quantile(0.01), quantile(0.99)};
  if (!(w.hi > w.lo)) w.hi = w.lo + 1;
  return w;
}

std::string slice_figure(const Volume& volume, const TriangleSoup& mesh,
                         const SliceRequest& request, const IntensityWindow& window) {
  const Plane& plane = plane_named(request.name);
  // The shown region in the plane's (u, v): the volume's world bounding box, or the request's.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  const auto& n = volume.size();
  for (int c = 0; c < 8; ++c) {
    const Vec3 w = volume.index_to_world(
        {c & 1 ? n[0] - 1.0 : 0.0, c >> 1 & 1 ? n[1] - 1.0 : 0.0, c >> 2 & 1 ? n[2] - 1.0 : 0.0});
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], w[a]), hi[a] = std::max(hi[a], w[a]);
  }
  if (request.half_width_mm > 0)
    for (int a : {plane.u, plane.v})
      lo[a] = request.centre[a] - request.half_width_mm,
      hi[a] = request.centre[a] + request.half_width_mm;
  const double extent = std::max(hi[plane.u] - lo[plane.u], hi[plane.v] - lo[plane.v]);
  const double voxel = std::max(volume.min_spacing(), extent / 1024);
  const int width = std::max(1, static_cast<int>(std::ceil((hi[plane.u] - lo[plane.u]) / voxel)));
  const int height = std::max(1, static_cast<int>(std::ceil((hi[plane.v] - lo[plane.v]) / voxel)));
  const double u0 = lo[plane.u], v0 = plane.v_up ? hi[plane.v] : lo[plane.v];
  const double v_sign = plane.v_up ? -1 : 1;
  std::vector<std::uint8_t> grey(std::size_t(width) * height, 0);
  const double scale = 255.0 / (window.hi - window.lo);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      Vec3 w;
      w[plane.axis] = request.position_mm;
      w[plane.u] = u0 + (x + 0.5) * voxel;
      w[plane.v] = v0 + v_sign * (y + 0.5) * voxel;
      const double s = nearest_voxel(volume, w);
      if (std::isfinite(s))
        grey[std::size_t(y) * width + x] =
            static_cast<std::uint8_t>(std::clamp((s - window.lo) * scale, 0.0, 255.0));
    }
  // Shown at an integer zoom that reaches 512 px on the long side; the overlay's coordinates
  // are display pixels, `pixel` mm each.
  const int zoom = std::max(1, static_cast<int>(std::ceil(512.0 / std::max(width, height))));
  const int dw = width * zoom, dh = height * zoom;
  const double pixel = voxel / zoom;
  auto px = [&](const Vec3& w) { return (w[plane.u] - u0) / pixel; };
  auto py = [&](const Vec3& w) { return v_sign * (w[plane.v] - v0) / pixel; };
  std::ostringstream d;
  d.precision(9);
  for (const auto& s : mesh_contour(mesh, plane.axis, request.position_mm)) {
    const double xa = px(s.a), ya = py(s.a), xb = px(s.b), yb = py(s.b);
    if (std::max(xa, xb) < 0 || std::min(xa, xb) > dw || std::max(ya, yb) < 0 ||
        std::min(ya, yb) > dh)
      continue;  // outside the shown region
    d << 'M' << xa << ' ' << ya << 'L' << xb << ' ' << yb;
  }
  std::ostringstream o;
  o.precision(12);
  o << "<figure class=\"slice\" id=\"" << html_escape(request.id)
    << "\"><div style=\"position: relative; width: " << dw << "px; height: " << dh << "px\">"
    << png_img(encode_png(grey, width, height, 1), dw, dh,
               std::string(plane.name) + " slice at " + format_number(request.position_mm) + " mm",
               true)
    << "\n<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"overlay\" width=\"" << dw
    << "\" height=\"" << dh << "\" style=\"position: absolute; left: 0; top: 0\" data-world=\"axis "
    << plane.axis << " u " << plane.u << " v " << plane.v << " u0 " << u0 << " v0 " << v0
    << " v_sign " << v_sign << " pixel " << pixel << " position " << request.position_mm
    << "\">\n<path class=\"contour\" fill=\"none\" stroke=\"#ff3030\" stroke-width=\"1.5\" d=\""
    << d.str() << "\"/>\n";
  if (request.marker)
    o << "<circle class=\"marker\" cx=\"" << px(*request.marker) << "\" cy=\""
      << py(*request.marker)
      << "\" r=\"12\" fill=\"none\" stroke=\"#00e0ff\" stroke-width=\"2\"/>\n";
  const double bar_mm = scale_bar_mm(hi[plane.u] - lo[plane.u]);
  const double bar_px = bar_mm / pixel;
  o << "<g class=\"scale-bar\" data-mm=\"" << bar_mm << "\"><rect x=\"10\" y=\"" << dh - 24
    << "\" width=\"" << bar_px
    << "\" height=\"5\" fill=\"white\" stroke=\"black\"/><text x=\"10\" y=\"" << dh - 30
    << "\" fill=\"white\" stroke=\"black\" stroke-width=\"0.3\" font-size=\"14\">"
    << format_number(bar_mm) << " mm</text></g>\n</svg></div>\n<figcaption>"
    << html_escape(request.caption.empty() ? std::string(plane.name) : request.caption) << " at "
    << format_number(request.position_mm) << " mm; grey window " << format_number(window.lo)
    << " to " << format_number(window.hi) << "; " << format_number(voxel) << " mm per image pixel"
    << "</figcaption></figure>\n";
  return o.str();
}

}  // namespace refine
