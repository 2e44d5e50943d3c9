#include "refine/qc/qc_pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <ostream>
#include <sstream>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/qc/png.h"

namespace refine {
namespace {

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v =
        (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

// Trilinear interpolation at a world point; NaN outside the grid.
double sample(const Volume& v, const Vec3& world) {
  const Vec3 idx = v.world_to_index(world);
  if (!v.contains_index(idx)) return NAN;
  const auto& n = v.size();
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    i0[a] = std::min(static_cast<int>(std::floor(idx[a])), n[a] - 2);
    i0[a] = std::max(i0[a], 0);
    f[a] = idx[a] - i0[a];
  }
  double s = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = c >> 1 & 1, dz = c >> 2 & 1;
    const double w = (dx ? f[0] : 1 - f[0]) * (dy ? f[1] : 1 - f[1]) * (dz ? f[2] : 1 - f[2]);
    if (w != 0) s += w * v.at(i0[0] + dx, i0[1] + dy, i0[2] + dz);
  }
  return s;
}

struct Plane {
  const char* name;
  int axis, u, v;
  bool v_up;  // coronal and sagittal: superior at the top
};
constexpr Plane kPlanes[3] = {
    {"axial", 2, 0, 1, false}, {"coronal", 1, 0, 2, true}, {"sagittal", 0, 1, 2, true}};

void write_slice(const std::string& path, const Volume& volume, const Mesh& mesh,
                 const Plane& plane, double position) {
  // The volume's world bounding box, projected on the plane.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  const auto& n = volume.size();
  for (int c = 0; c < 8; ++c) {
    const Vec3 w = volume.index_to_world(
        {c & 1 ? n[0] - 1.0 : 0.0, c >> 1 & 1 ? n[1] - 1.0 : 0.0, c >> 2 & 1 ? n[2] - 1.0 : 0.0});
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], w[a]), hi[a] = std::max(hi[a], w[a]);
  }
  const double extent = std::max(hi[plane.u] - lo[plane.u], hi[plane.v] - lo[plane.v]);
  const double pixel = std::max(volume.min_spacing(), extent / 1024);
  const int width = std::max(1, static_cast<int>(std::ceil((hi[plane.u] - lo[plane.u]) / pixel)));
  const int height = std::max(1, static_cast<int>(std::ceil((hi[plane.v] - lo[plane.v]) / pixel)));
  auto world_of = [&](double px, double py) {
    Vec3 w;
    w[plane.axis] = position;
    w[plane.u] = lo[plane.u] + px * pixel;
    w[plane.v] = plane.v_up ? hi[plane.v] - py * pixel : lo[plane.v] + py * pixel;
    return w;
  };
  std::vector<double> values(std::size_t(width) * height);
  double vmin = 1e300, vmax = -1e300;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double s = sample(volume, world_of(x + 0.5, y + 0.5));
      values[std::size_t(y) * width + x] = s;
      if (std::isfinite(s)) vmin = std::min(vmin, s), vmax = std::max(vmax, s);
    }
  std::vector<std::uint8_t> grey(values.size(), 0);
  const double scale = vmax > vmin ? 255.0 / (vmax - vmin) : 0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (std::isfinite(values[i])) grey[i] = static_cast<std::uint8_t>((values[i] - vmin) * scale);
  std::ostringstream d;
  d.precision(9);
  for (const auto& s : mesh_contour(mesh, plane.axis, position)) {
    auto px = [&](const Vec3& w) { return (w[plane.u] - lo[plane.u]) / pixel; };
    auto py = [&](const Vec3& w) {
      return plane.v_up ? (hi[plane.v] - w[plane.v]) / pixel : (w[plane.v] - lo[plane.v]) / pixel;
    };
    d << "M" << px(s.a) << ' ' << py(s.a) << "L" << px(s.b) << ' ' << py(s.b);
  }
  write_file_atomically(path, [&](std::ostream& o) {
    o.precision(12);
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
      << "\" viewBox=\"0 0 " << width << ' ' << height << "\" data-world=\"axis " << plane.axis
      << " u " << plane.u << " v " << plane.v << " u0 " << lo[plane.u] << " v0 "
      << (plane.v_up ? hi[plane.v] : lo[plane.v]) << " v_sign " << (plane.v_up ? -1 : 1)
      << " pixel " << pixel << " position " << position << "\">\n"
      << "  <title>" << plane.name << " slice at " << position << " mm with the mesh contour"
      << "</title>\n  <image width=\"" << width << "\" height=\"" << height
      << "\" href=\"data:image/png;base64," << base64(encode_png_grey(grey, width, height))
      << "\"/>\n  <path id=\"contour\" fill=\"none\" stroke=\"#ff3030\" stroke-width=\"0.6\" d=\""
      << d.str() << "\"/>\n</svg>\n";
  });
}

void write_histogram(const std::string& path, const MeshQuality& before, const MeshQuality& after) {
  const int w = 440, h = 240, left = 40, bottom = 200, bar = 18;
  int most = 1;
  for (int i = 0; i < 10; ++i)
    most = std::max({most, before.q_area_histogram[i], after.q_area_histogram[i]});
  write_file_atomically(path, [&](std::ostream& o) {
    o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h
      << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "  <title>q_area histogram: before (grey) and after (blue)</title>\n"
      << "  <line x1=\"" << left << "\" y1=\"" << bottom << "\" x2=\"" << w - 10 << "\" y2=\""
      << bottom << "\" stroke=\"black\"/>\n";
    for (int i = 0; i < 10; ++i) {
      const int x = left + i * 2 * bar;
      for (int k = 0; k < 2; ++k) {
        const int count = k ? after.q_area_histogram[i] : before.q_area_histogram[i];
        const int bh = static_cast<int>(std::lround(160.0 * count / most));
        o << "  <rect class=\"" << (k ? "after" : "before") << "\" data-count=\"" << count
          << "\" x=\"" << x + k * (bar - 4) << "\" y=\"" << bottom - bh << "\" width=\"" << bar - 5
          << "\" height=\"" << bh << "\" fill=\"" << (k ? "#3070d0" : "#a0a0a0") << "\"/>\n";
      }
      o << "  <text x=\"" << x << "\" y=\"" << bottom + 14 << "\">" << i / 10.0 << "</text>\n";
    }
    o << "  <text x=\"" << left << "\" y=\"20\">q_area: before mean " << before.q_area.mean
      << ", after mean " << after.q_area.mean << "</text>\n</svg>\n";
  });
}

}  // namespace

std::vector<ContourSegment> mesh_contour(const Mesh& mesh, int axis, double position) {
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

void write_qc_pictures(const std::string& directory, const Volume& volume, const Mesh& mesh,
                       const MeshQuality& before, const MeshQuality& after) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (!std::filesystem::is_directory(directory, ec))
    throw IoError(directory + ": cannot create the QC directory");
  Vec3 lo = mesh.positions.front(), hi = lo;
  for (const auto& p : mesh.positions)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  for (const auto& plane : kPlanes)
    write_slice(directory + "/" + plane.name + ".svg", volume, mesh, plane,
                0.5 * (lo[plane.axis] + hi[plane.axis]));
  write_histogram(directory + "/q_area_histogram.svg", before, after);
}

}  // namespace refine
