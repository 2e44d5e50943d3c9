// The QC page: its drawn contour lies on the edge, its numbers are the run's, its pictures are
// real PNGs; the renderer, the edge fit, the warning capture and the batch index.
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "refine/core/log.h"
#include "refine/core/warning_capture.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/ops/edge_detector.h"
#include "refine/protocol/protocol.h"
#include "refine/qc/batch_index.h"
#include "refine/qc/edge_fit.h"
#include "refine/qc/png.h"
#include "refine/qc/qc_page.h"
#include "refine/qc/qc_summary.h"
#include "refine/qc/slice_view.h"
#include "refine/qc/surface_render.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

struct SliceFrame {
  int axis = 0, u = 0, v = 0;
  double u0 = 0, v0 = 0, v_sign = 1, pixel = 1, position = 0;
};

SliceFrame frame_at(const std::string& html, std::size_t at) {
  SliceFrame f;
  std::sscanf(html.c_str() + at + 12,
              "axis %d u %d v %d u0 %lf v0 %lf v_sign %lf pixel %lf position %lf", &f.axis, &f.u,
              &f.v, &f.u0, &f.v0, &f.v_sign, &f.pixel, &f.position);
  return f;
}

// The refined paper sphere, its detector and the protocol's result, shared by the tests.
struct RefinedSphere {
  PhantomSpec spec = paper_sphere_spec();
  Volume volume = render_phantom(spec);
  Mesh initial = initial_mesh(spec.objects[0], InitialMeshSpec{});
  EdgeDetectorParams ep = [] {
    EdgeDetectorParams p;
    p.max_distance_mm = 3;
    return p;
  }();
  ScaleSpaceEdgeDetector detector{volume, ep};
  ProtocolResult result = [this] {
    ProtocolParams pp;
    pp.target_quality = 0.9;
    return run_protocol(initial, detector, pp);
  }();
};

// The sum of one series' bar counts in the histogram titled `title`; -1 when there is none.
int histogram_total(const std::string& html, const std::string& title, const std::string& series) {
  const auto hist = html.find("<title>" + title + "</title>");
  if (hist == std::string::npos) return -1;
  int total = 0;
  const std::string key = "class=\"series-" + series + "\" data-count=\"";
  for (std::size_t at = html.find(key, hist); at < html.find("</svg>", hist);
       at = html.find(key, at + 1))
    total += std::atoi(html.c_str() + at + key.size());
  return total;
}

double longest_edge(const Mesh& m) {
  double longest = 0;
  for (const auto& t : m.triangles())
    for (int c = 0; c < 3; ++c)
      longest = std::max(longest, norm(m.position(t[c]) - m.position(t[(c + 1) % 3])));
  return longest;
}

const RefinedSphere& sphere() {
  static const RefinedSphere s;
  return s;
}

// The refined sphere's QC page, written into a fresh directory (returned).
std::string sphere_page(const std::string& name) {
  const RefinedSphere& s = sphere();
  const std::string dir = scratch_dir(name);
  QcRunInfo info;
  info.name = "paper sphere";
  info.exit_status = "success";
  write_qc_page(dir, s.volume, s.initial, s.result, s.detector, info);
  return dir;
}

std::vector<std::uint8_t> decode_png(const std::string& bytes, int* w, int* h, int channels) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  EXPECT_TRUE(png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()));
  image.format = channels == 1 ? PNG_FORMAT_GRAY : PNG_FORMAT_RGB;
  std::vector<std::uint8_t> out(PNG_IMAGE_SIZE(image));
  EXPECT_TRUE(png_image_finish_read(&image, nullptr, out.data(), 0, nullptr));
  *w = static_cast<int>(image.width);
  *h = static_cast<int>(image.height);
  return out;
}

}  // namespace

TEST(Qc, PngRoundTripsThroughLibpng) {
  for (int channels : {1, 3}) {
    std::vector<std::uint8_t> pixels(37 * 11 * channels);
    for (std::size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<std::uint8_t>(i * 7);
    int w = 0, h = 0;
    EXPECT_EQ(decode_png(encode_png(pixels, 37, 11, channels), &w, &h, channels), pixels);
    EXPECT_EQ(w, 37);
    EXPECT_EQ(h, 11);
  }
  EXPECT_THROW(encode_png({1, 2, 3}, 2, 2, 1), std::invalid_argument);
}

TEST(Qc, PageContourLiesOnTheEdgeInEveryPlane) {
  const RefinedSphere& s = sphere();
  const std::string dir = sphere_page("qc");
  const std::string html = read_text(dir + "/index.html");
  // Self-contained: every image inline, nothing linked or loaded from elsewhere.
  for (std::size_t at = html.find(" src=\""); at != std::string::npos;
       at = html.find(" src=\"", at + 1))
    EXPECT_EQ(html.compare(at + 6, 15, "data:image/png;"), 0);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find(" href=\""), std::string::npos);
  const Mesh& m = s.result.mesh;
  const double longest = longest_edge(m);
  int slices = 0;
  for (std::size_t at = html.find("data-world=\""); at != std::string::npos;
       at = html.find("data-world=\"", at + 1), ++slices) {
    const SliceFrame f = frame_at(html, at);
    const auto d0 = html.find(" d=\"", at) + 4;
    std::istringstream path(html.substr(d0, html.find('"', d0) - d0));
    char op;
    double x, y;
    int points = 0;
    double worst = 0;
    while (path >> op >> x >> y) {
      Vec3 w;
      w[f.axis] = f.position;
      w[f.u] = f.u0 + x * f.pixel;
      w[f.v] = f.v0 + f.v_sign * y * f.pixel;
      worst = std::max(worst, std::abs(signed_distance(s.spec.objects[0], w)));
      ++points;
    }
    std::printf("slice %d (axis %d): %d contour points, farthest %.4f mm from the surface\n",
                slices, f.axis, points, worst);
    EXPECT_GT(points, slices < 3 ? 40 : 4);
    // Off the surface by no more than a chord of the mesh sags (the vertices are on the edge
    // to 0.002 voxel): the longest edge L on radius R sags L^2 / 8R, a triangle 4/3 of that.
    EXPECT_LT(worst, longest * longest / (6 * 12.5) + 0.01);
    // Shown at 512 px or more on the long side.
    const auto fig = html.rfind("<img width=\"", at);
    const int width = std::atoi(html.c_str() + fig + 12);
    EXPECT_GE(width, 512);
  }
  EXPECT_EQ(slices, 6);  // three through the centre, three through the worst-fitting vertex
  EXPECT_NE(html.find("image-rendering: pixelated"), std::string::npos);
  // The q_area histogram's "after" bars count every triangle of the refined mesh.
  EXPECT_EQ(histogram_total(html, "q_area per triangle", "after"), static_cast<int>(m.n_faces()));
  const QcSummary summary = read_qc_summary(dir + "/summary.json");
  EXPECT_EQ(summary.vertices, static_cast<int>(m.n_vertices()));
  EXPECT_DOUBLE_EQ(summary.mean_q_area, s.result.final_quality.q_area.mean);
  EXPECT_LT(summary.edge_fit_mean_mm, 0.01);  // the vertices sit on the edge after ED
}

TEST(Qc, BlurAndWallThicknessAppearWhenTheRunHasThem) {
  const RefinedSphere& s = sphere();
  const std::string dir = scratch_dir("qc_walls");
  QcRunInfo info;
  info.name = "with walls";
  info.blur_sigma_mm = Vec3{0.75, 0.75, 0.75};
  info.blur_estimated = true;
  info.wall_thickness_mm = {1.0, 2.0, 2.5, 4.0};
  info.warnings = {"warning: one <b>"};
  write_qc_page(dir, s.volume, s.initial, s.result, s.detector, info);
  const std::string html = read_text(dir + "/index.html");
  EXPECT_NE(html.find("Blur (PSF sigma): 0.75 mm (estimated from the image)"), std::string::npos);
  EXPECT_NE(html.find("<li>warning: one &lt;b&gt;</li>"), std::string::npos);
  EXPECT_EQ(histogram_total(html, "wall thickness per vertex", "walls"), 4);
  // Without them the page says so.
  const std::string plain = read_text(sphere_page("qc_no_walls") + "/index.html");
  EXPECT_NE(plain.find("Blur (PSF sigma): not measured by this run"), std::string::npos);
  EXPECT_NE(plain.find("Wall thickness: not measured by this run"), std::string::npos);
}

TEST(Qc, EdgeFitMeasuresAKnownOffsetWithItsSign) {
  const RefinedSphere& s = sphere();
  TriangleSoup moved = s.result.mesh.to_soup();
  const std::vector<Vec3> normals = vertex_normals(moved);
  for (std::size_t v = 0; v < moved.positions.size(); ++v)
    moved.positions[v] = moved.positions[v] + normals[v] * 0.4;  // outwards: edge is inside
  const EdgeFit fit = measure_edge_fit(moved, s.detector, 2);
  double mean_signed = 0;
  int n = 0;
  for (double d : fit.measured_signed_mm)
    if (!std::isnan(d)) mean_signed += d, ++n;
  mean_signed /= n;
  std::printf("moved out by 0.4 mm: mean signed fit %.4f mm, mean |fit| %.4f over %d\n",
              mean_signed, fit.mean_abs_mm, n);
  EXPECT_EQ(n, static_cast<int>(moved.positions.size()));
  EXPECT_NEAR(mean_signed, -0.4, 0.03);
  EXPECT_NEAR(fit.mean_abs_mm, 0.4, 0.03);
  EXPECT_EQ(measure_edge_fit(moved, s.detector, 1).measured_signed_mm,
            fit.measured_signed_mm);                        // any threads
  EXPECT_EQ(fit.vertex_signed_mm, fit.measured_signed_mm);  // all were measured
  // A strided subset: every vertex gets a value from a measured one.
  const EdgeFit part = measure_edge_fit(moved, s.detector, 2, 100);
  ASSERT_EQ(part.measured.size(), 100u);
  for (std::size_t i = 0; i < part.measured.size(); ++i)
    EXPECT_EQ(part.measured_signed_mm[i], fit.measured_signed_mm[part.measured[i]]);
  for (double d : part.vertex_signed_mm) EXPECT_NEAR(d, -0.4, 0.1);
}

TEST(Qc, WindowComesFromTheIntensitiesNearTheSurface) {
  const RefinedSphere& s = sphere();
  const IntensityWindow w = window_near_surface(s.volume, s.result.mesh.to_soup());
  EXPECT_NEAR(w.lo, 0, 1);  // background 0, object 100
  EXPECT_NEAR(w.hi, 100, 1);
}

TEST(Qc, RendererShowsTheNearerSurfaceAndTheTrueSilhouette) {
  // Two spheres on the line of sight of the anterior view (looking along +y): the one at
  // smaller y is in front. Triangle values 1 on it, 0 behind.
  Ellipsoid front{{0, -30, 0}, {10, 10, 10}}, back{{0, 30, 0}, {10, 10, 10}};
  InitialMeshSpec exact;
  exact.subdivisions = 4;
  exact.max_deviation_mm = 0;
  exact.tangential_jitter = 0;
  exact.flip_fraction = 0;
  TriangleSoup both = initial_mesh(front, exact).to_soup();
  std::vector<double> values(both.triangles.size(), 1.0);
  append(both, initial_mesh(back, exact).to_soup());
  values.resize(both.triangles.size(), 0.0);
  const SurfaceRaster r = rasterize_surface(both, standard_views()[0], 200);
  const std::vector<std::uint8_t> rgb =
      colour_surface(r, both, {nullptr, &values, ColourMap::Sequential, 0, 1});
  const std::size_t centre = std::size_t(r.height / 2) * r.width + r.width / 2;
  ASSERT_GE(r.face[centre], 0);
  EXPECT_EQ(values[r.face[centre]], 1.0);  // the front sphere hides the back one
  const Rgb yellow = colour_of(ColourMap::Sequential, 1);
  EXPECT_GT(rgb[centre * 3], rgb[centre * 3 + 2]);  // yellow-ish (red over blue), shaded
  EXPECT_EQ(yellow[0] > yellow[2], true);
  // The silhouette: a disc of radius 10 mm in a 20 mm wide picture of 196 px.
  int covered = 0;
  for (int f : r.face) covered += f >= 0;
  const double mm_per_px = 20.0 / (r.width - 4);
  const double area = covered * mm_per_px * mm_per_px;
  std::printf("silhouette %.2f mm^2, disc %.2f\n", area, M_PI * 100);
  EXPECT_NEAR(area, M_PI * 100, 0.02 * M_PI * 100);
}

TEST(Qc, WarningsAreCapturedEvenWhenTheConsoleIsQuiet) {
  auto log = logger();
  const auto level = log->level();
  log->set_level(spdlog::level::err);
  {
    WarningCapture capture;
    log->warn("something to see {}", 42);
    log->info("not a warning");
    EXPECT_EQ(capture.messages(), std::vector<std::string>{"warning: something to see 42"});
    EXPECT_EQ(log->sinks().size(), 2u);
  }
  EXPECT_EQ(log->sinks().size(), 1u);
  EXPECT_EQ(log->level(), spdlog::level::err);
  log->set_level(level);
}

TEST(Qc, BatchIndexHasARowPerRunAndMarksTheFailedOne) {
  const std::string root = scratch_dir("qc_batch");
  std::string dirs;
  for (int i = 1; i <= 4; ++i) {
    const std::string s = root + "/sub-0" + std::to_string(i);
    ASSERT_EQ(run_make_phantom("-o " + s + ".nrrd --mesh " + s + ".ply --radius " +
                               std::to_string(9 + i) + " --seed " + std::to_string(i))
                  .exit_code,
              0);
    // The fourth cannot reach its target in one cycle: exit 3, the best mesh written.
    const auto r =
        run_refine_mesh(s + ".nrrd " + s + ".ply -o " + s + ".vtk --qc " + s + "_qc --quiet" +
                        (i == 4 ? " --quality 0.99 --max-cycles 1" : ""));
    ASSERT_EQ(r.exit_code, i == 4 ? 3 : 0) << r.output;
    dirs += " " + s + "_qc";
  }
  const std::string failed_page = read_text(root + "/sub-04_qc/index.html");
  EXPECT_NE(failed_page.find("data-exit-code=\"3\""), std::string::npos);
  EXPECT_NE(failed_page.find("<li>warning: target not reached"), std::string::npos);  // --quiet
  const auto r = run_refine_mesh("qc-index" + dirs + " -o " + root + "/index.html");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string page = read_text(root + "/index.html");
  int rows = 0, failed = 0;
  for (std::size_t at = page.find("<tr class=\""); at != std::string::npos;
       at = page.find("<tr class=\"", at + 1)) {
    ++rows;
    const std::string marked = "failed\" data-exit-code=\"3\"";
    if (page.compare(at + 11, 7, "failed\"") == 0) {
      ++failed;
      EXPECT_EQ(page.compare(at + 11, marked.size(), marked), 0);
    }
  }
  EXPECT_EQ(rows, 4);
  EXPECT_EQ(failed, 1);
  for (int i = 1; i <= 4; ++i)
    EXPECT_NE(page.find("href=\"sub-0" + std::to_string(i) + "_qc/index.html\">sub-0" +
                        std::to_string(i) + "_qc</a>"),
              std::string::npos);
  // A directory without a summary is a row of its own, marked; a missing one is refused.
  std::filesystem::create_directories(root + "/empty");
  const auto with_empty =
      run_refine_mesh("qc-index" + dirs + " " + root + "/empty -o " + root + "/index2.html");
  EXPECT_EQ(with_empty.exit_code, 0) << with_empty.output;
  EXPECT_NE(with_empty.output.find("5 runs, 2 failed"), std::string::npos) << with_empty.output;
  EXPECT_EQ(run_refine_mesh("qc-index " + root + "/missing -o " + root + "/x.html").exit_code, 1);
  EXPECT_FALSE(file_exists(root + "/x.html"));
}

TEST(Qc, AnUnusableQcDirectoryIsRefusedBeforeTheWork) {
  const std::string root = scratch_dir("qc_refused");
  ASSERT_EQ(run_make_phantom("-o " + root + "/s.nrrd --mesh " + root + "/s.ply").exit_code, 0);
  write_text(root + "/a_file", "x");
  for (const std::string& qc : {root + "/a_file", root + "/a_file/below"}) {
    const auto r =
        run_refine_mesh(root + "/s.nrrd " + root + "/s.ply -o " + root + "/out.vtk --qc " + qc);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(qc + ": the QC directory"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("vertices, "), std::string::npos) << "the work started";
    EXPECT_FALSE(file_exists(root + "/out.vtk"));
  }
}

namespace {

// Debian's Chromium, headless; empty when it is not installed.
std::string chromium() {
  for (const char* name : {"chromium", "chromium-browser"})
    if (run_command(std::string(name) + " --version").exit_code == 0) return name;
  return {};
}

// Loads `page` in headless Chromium with `probe` (a script) appended to its body, and returns
// what the probe left in <pre id="probe"> as JSON: the DOM after the page's load event.
nlohmann::json probe_in_browser(const std::string& browser, const std::string& page,
                                const std::string& probe) {
  std::string html = read_text(page);
  const std::string wrapped = page + ".probe.html";
  // Errors are collected from the first script on, before anything of the page runs.
  const std::string catcher =
      "<script>window.probeErrors = []; window.addEventListener('error', e => "
      "window.probeErrors.push(String(e.message || e.target.outerHTML.slice(0, 80))), "
      "true);</script>";
  html.insert(html.find("<head>") + 6, catcher);
  html.insert(html.rfind("</body>"),
              "<script>window.addEventListener('load', () => {" + probe + "});</script>");
  write_text(wrapped, html);
  const auto r = run_command(browser +
                             " --headless --no-sandbox --disable-gpu --disable-dev-shm-usage "
                             "--allow-file-access-from-files --virtual-time-budget=10000 "
                             "--window-size=1400,1000 --dump-dom file://" +
                             wrapped + " 2>/dev/null");
  EXPECT_EQ(r.exit_code, 0);
  const auto at = r.output.find("<pre id=\"probe\">");
  if (at == std::string::npos) {
    ADD_FAILURE() << "the probe did not run; the DOM:\n" << r.output.substr(0, 2000);
    return {};
  }
  std::string text = r.output.substr(at + 16, r.output.find("</pre>", at) - at - 16);
  for (const auto& [entity, c] : {std::pair{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}})
    for (std::size_t p = text.find(entity); p != std::string::npos; p = text.find(entity, p))
      text.replace(p, std::strlen(entity), c);
  return nlohmann::json::parse(text);
}

constexpr const char* kReport =
    "const pre = document.createElement('pre'); pre.id = 'probe';"
    "pre.textContent = JSON.stringify(out); document.body.appendChild(pre);";

}  // namespace

TEST(QcBrowser, PageRendersEveryImageAndTheContourOnTheTrueSurface) {
  const std::string browser = chromium();
  if (browser.empty())
    GTEST_SKIP() << "chromium is not installed (apt-get install chromium; .ci/build.sh test does)";
  const RefinedSphere& s = sphere();
  const std::string dir = sphere_page("qc_browser");
  // Per overlay: the drawn contour sampled along its length, in the image's own rendered
  // pixels (screen position minus the image's), with the image's rendered size and style.
  const nlohmann::json out = probe_in_browser(browser, dir + "/index.html", R"(
    const out = {errors: window.probeErrors, images: 0, broken: 0, slices: []};
    for (const img of document.querySelectorAll('img')) {
      out.images++;
      if (!(img.complete && img.naturalWidth > 0)) out.broken++;
    }
    for (const svg of document.querySelectorAll('svg.overlay')) {
      const img = svg.parentElement.querySelector('img');
      const box = img.getBoundingClientRect();
      const path = svg.querySelector('path.contour');
      const m = path.getScreenCTM(), length = path.getTotalLength(), points = [];
      for (let i = 0; i < 400; ++i) {
        const p = path.getPointAtLength(length * i / 400);
        points.push([m.a * p.x + m.c * p.y + m.e - box.left, m.b * p.x + m.d * p.y + m.f - box.top]);
      }
      out.slices.push({world: svg.dataset.world, width: box.width, height: box.height,
                       rendering: getComputedStyle(img).imageRendering, points: points});
    }
  )" + std::string(kReport));
  ASSERT_TRUE(out.is_object());
  EXPECT_TRUE(out["errors"].empty()) << out["errors"].dump();
  EXPECT_GE(out["images"].get<int>(), 12);  // 6 slices, 6 surface pictures
  EXPECT_EQ(out["broken"].get<int>(), 0);
  ASSERT_EQ(out["slices"].size(), 6u);
  const Mesh& m = s.result.mesh;
  const double longest = longest_edge(m);
  for (const auto& slice : out["slices"]) {
    const std::string world = "data-world=\"" + slice["world"].get<std::string>();
    const SliceFrame f = frame_at(world, 0);
    EXPECT_GE(std::max(slice["width"].get<double>(), slice["height"].get<double>()), 512);
    EXPECT_EQ(slice["rendering"], "pixelated");
    double worst = 0;
    for (const auto& p : slice["points"]) {
      Vec3 w;
      w[f.axis] = f.position;
      w[f.u] = f.u0 + p[0].get<double>() * f.pixel;
      w[f.v] = f.v0 + f.v_sign * p[1].get<double>() * f.pixel;
      worst = std::max(worst, std::abs(signed_distance(s.spec.objects[0], w)));
    }
    std::printf("rendered contour on axis %d: farthest %.4f mm from the true surface\n", f.axis,
                worst);
    // As drawn in the browser: within the chord sag plus a hundredth of a display pixel.
    EXPECT_LT(worst, longest * longest / (6 * 12.5) + 0.01 + 0.01 * f.pixel);
  }
}

TEST(QcBrowser, BatchIndexShowsItsThumbnailsAndSortsByAColumn) {
  const std::string browser = chromium();
  if (browser.empty())
    GTEST_SKIP() << "chromium is not installed (apt-get install chromium; .ci/build.sh test does)";
  const std::string root = scratch_dir("qc_browser_batch");
  const std::string thumbnail = read_text(sphere_page("qc_browser_thumbnail") + "/thumbnail.png");
  std::vector<std::string> dirs;
  for (double q : {0.7, 0.9, 0.8}) {
    QcSummary s;
    s.name = "run q " + std::to_string(q);
    s.mean_q_area = q;
    s.exit_status = "success";
    dirs.push_back(root + "/" + std::to_string(dirs.size()));
    std::filesystem::create_directories(dirs.back());
    write_qc_summary(dirs.back() + "/summary.json", s);
    write_text(dirs.back() + "/thumbnail.png", thumbnail);
  }
  write_batch_index(root + "/index.html", dirs);
  const nlohmann::json out = probe_in_browser(browser, root + "/index.html", R"(
    const q = () => Array.from(document.querySelectorAll('#runs tbody tr'), r => r.cells[2].textContent);
    const out = {errors: window.probeErrors, before: q(), images: 0, broken: 0};
    for (const img of document.querySelectorAll('img')) {
      out.images++;
      if (!(img.complete && img.naturalWidth > 0)) out.broken++;
    }
    document.querySelectorAll('#runs th')[2].click();
    out.up = q();
    document.querySelectorAll('#runs th')[2].click();
    out.down = q();
  )" + std::string(kReport));
  ASSERT_TRUE(out.is_object());
  EXPECT_TRUE(out["errors"].empty()) << out["errors"].dump();
  EXPECT_EQ(out["images"], 3);  // the thumbnails
  EXPECT_EQ(out["broken"], 0);
  EXPECT_EQ(out["before"], nlohmann::json({"0.7", "0.9", "0.8"}));
  EXPECT_EQ(out["up"], nlohmann::json({"0.7", "0.8", "0.9"}));
  EXPECT_EQ(out["down"], nlohmann::json({"0.9", "0.8", "0.7"}));
}
