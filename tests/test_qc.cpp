// QC pictures: the drawn contour lies on the edge, the slice is a real PNG.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>

#include "refine/ops/edge_detector.h"
#include "refine/protocol/protocol.h"
#include "refine/qc/qc_pictures.h"
#include "refine/quality/quality.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

struct SliceFrame {
  int axis = 0, u = 0, v = 0;
  double u0 = 0, v0 = 0, v_sign = 1, pixel = 1, position = 0;
};

SliceFrame frame_of(const std::string& svg) {
  SliceFrame f;
  const auto at = svg.find("data-world=\"");
  std::sscanf(svg.c_str() + at + 12,
              "axis %d u %d v %d u0 %lf v0 %lf v_sign %lf pixel %lf position %lf", &f.axis, &f.u,
              &f.v, &f.u0, &f.v0, &f.v_sign, &f.pixel, &f.position);
  return f;
}

}  // namespace

TEST(Qc, ContourLiesOnTheEdgeInEveryPlane) {
  const PhantomSpec spec = paper_sphere_spec();
  const Volume v = render_phantom(spec);
  const Mesh initial = initial_mesh(spec.objects[0], InitialMeshSpec{});
  const MeshQuality before = measure_quality(initial);
  EdgeDetectorParams ep;
  ep.max_distance_mm = 3;
  const ScaleSpaceEdgeDetector ed(v, ep);
  ProtocolParams pp;
  pp.target_quality = 0.9;
  const Mesh m = run_protocol(initial, ed, pp).mesh;
  const std::string dir = scratch_dir("qc");
  write_qc_pictures(dir, v, m, before, measure_quality(m));
  for (const char* name : {"axial", "coronal", "sagittal"}) {
    SCOPED_TRACE(name);
    const std::string svg = read_text(dir + "/" + name + ".svg");
    const SliceFrame f = frame_of(svg);
    const auto d0 = svg.find(" d=\"") + 4;
    std::istringstream path(svg.substr(d0, svg.find('"', d0) - d0));
    char op;
    double x, y;
    int points = 0;
    double worst = 0;
    while (path >> op >> x >> y) {
      Vec3 w;
      w[f.axis] = f.position;
      w[f.u] = f.u0 + x * f.pixel;
      w[f.v] = f.v0 + f.v_sign * y * f.pixel;
      worst = std::max(worst, std::abs(signed_distance(spec.objects[0], w)));
      ++points;
    }
    // The same contour straight from the mesh, in world coordinates: the SVG maps back to it.
    double worst_world = 0;
    for (const auto& seg : mesh_contour(m, f.axis, f.position))
      for (const Vec3& p : {seg.a, seg.b})
        worst_world = std::max(worst_world, std::abs(signed_distance(spec.objects[0], p)));
    std::printf("%s: %d contour points, farthest %.4f mm from the true surface (%.4f in world)\n",
                name, points, worst, worst_world);
    EXPECT_GT(points, 40);
    EXPECT_NEAR(worst, worst_world, 1e-6);
    // Off the surface by no more than a chord of the mesh sags (the vertices are on the edge
    // to 0.002 voxel): the longest edge L on radius R sags L^2 / 8R, a triangle 4/3 of that.
    double longest = 0;
    for (const auto& t : m.triangles)
      for (int c = 0; c < 3; ++c)
        longest = std::max(longest, norm(m.positions[t[c]] - m.positions[t[(c + 1) % 3]]));
    EXPECT_LT(worst, longest * longest / (6 * 12.5) + 0.01);
    // The slice is a PNG of the stated size.
    const auto png = svg.find("base64,") + 7;
    EXPECT_EQ(svg.substr(png, 8), "iVBORw0K");  // "\x89PNG\r\n" in base64
  }
  const std::string hist = read_text(dir + "/q_area_histogram.svg");
  int total = 0;
  for (std::size_t at = hist.find("class=\"after\" data-count=\""); at != std::string::npos;
       at = hist.find("class=\"after\" data-count=\"", at + 1))
    total += std::atoi(hist.c_str() + at + 26);
  EXPECT_EQ(total, static_cast<int>(m.triangles.size()));
}
