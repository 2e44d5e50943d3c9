#include "refine/qc/qc_page.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <utility>

#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/core/parallel.h"
#include "refine/protocol/report.h"
#include "refine/qc/colour_map.h"
#include "refine/qc/edge_fit.h"
#include "refine/qc/histogram.h"
#include "refine/qc/html.h"
#include "refine/qc/png.h"
#include "refine/qc/qc_summary.h"
#include "refine/qc/slice_view.h"
#include "refine/qc/surface_render.h"
#include "refine/quality/quality.h"

namespace refine {
namespace {

constexpr const char* kBefore = "#a0a0a0";
constexpr const char* kAfter = "#3070d0";
constexpr int kSurfaceSize = 300, kThumbnailSize = 120;
// Vertices searched for the edge fit: as many as the protocol's inaccuracy uses triangles
// (a standard error of about 1.4 % of the spread), about 0.6 s on two cores.
constexpr std::size_t kEdgeFitVertices = 5000;

struct TriangleMeasures {
  std::vector<double> q_area, min_angle_deg;
};

TriangleMeasures measure_triangles(const TriangleSoup& m) {
  TriangleMeasures out;
  for (const auto& t : m.triangles) {
    const auto q = triangle_quality(m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]);
    out.q_area.push_back(q.q_area);
    out.min_angle_deg.push_back(q.min_angle_deg);
  }
  return out;
}

std::string before_after_histogram(const std::string& title, const std::string& x_label,
                                   const std::vector<double>& edges,
                                   const std::vector<double>& before,
                                   const std::vector<double>& after) {
  return histogram_svg({title,
                        x_label,
                        edges,
                        {{"before", kBefore, bin_counts(before, edges)},
                         {"after", kAfter, bin_counts(after, edges)}}});
}

std::string one_series_histogram(const std::string& title, const std::string& x_label,
                                 const std::vector<double>& edges, const std::string& name,
                                 const std::vector<double>& values) {
  return histogram_svg({title, x_label, edges, {{name, kAfter, bin_counts(values, edges)}}});
}

std::string key_value_table(const std::vector<std::pair<std::string, std::string>>& rows) {
  std::string o = "<table>\n";
  for (const auto& [k, v] : rows)
    o += "<tr><th class=\"text\">" + html_escape(k) + "</th><td class=\"text\">" + html_escape(v) +
         "</td></tr>\n";
  return o + "</table>\n";
}

std::string step_table(const std::vector<StepRow>& rows) {
  std::ostringstream o;
  o << "<table id=\"steps\">\n<tr><th>#</th><th class=\"text\">step</th><th>vertices</th>"
       "<th>triangles</th><th>mean q_area</th><th>min q_area</th><th>mean min angle</th>"
       "<th>min angle</th><th>inaccuracy mm</th><th>mean move mm</th><th>max move mm</th>"
       "<th>swaps</th><th>splits</th><th>collapses</th><th>held back</th><th>s</th></tr>\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const StepRow& r = rows[i];
    o << "<tr><td>" << i << "</td><td class=\"text\">" << html_escape(r.operation)
      << (r.rejected ? " (undone)" : "") << "</td><td>" << r.vertices << "</td><td>" << r.triangles
      << "</td><td>" << format_number(r.mean_q_area) << "</td><td>" << format_number(r.min_q_area)
      << "</td><td>" << format_number(r.mean_min_angle_deg) << "</td><td>"
      << format_number(r.min_angle_deg) << "</td><td>" << format_number(r.inaccuracy_mm)
      << "</td><td>" << format_number(r.mean_move_mm) << "</td><td>" << format_number(r.max_move_mm)
      << "</td><td>" << r.swaps << "</td><td>" << r.splits << "</td><td>" << r.collapses
      << "</td><td>" << r.held_back << "</td><td>" << format_number(r.seconds, 3) << "</td></tr>\n";
  }
  return o.str() + "</table>\n";
}

std::string surface_section(const TriangleSoup& mesh, const EdgeFit& fit, double fit_range,
                            const TriangleMeasures& after, int threads,
                            std::string* thumbnail_png) {
  const SurfaceColouring by_fit{&fit.vertex_signed_mm, nullptr, ColourMap::Diverging, -fit_range,
                                fit_range};
  const SurfaceColouring by_q{nullptr, &after.q_area, ColourMap::Sequential, 0, 1};
  // Each view rasterized once (and the thumbnail: the first view, small), on its own thread;
  // pngs[view][colouring].
  const auto& views = standard_views();
  std::vector<std::array<std::string, 2>> pngs(views.size() + 1);
  std::vector<std::array<int, 2>> sizes(views.size() + 1);
  parallel_for(views.size() + 1, threads, [&](std::size_t i) {
    const bool thumb = i == views.size();
    const SurfaceRaster r =
        rasterize_surface(mesh, views[thumb ? 0 : i], thumb ? kThumbnailSize : kSurfaceSize);
    sizes[i] = {r.width, r.height};
    pngs[i][0] = encode_png(colour_surface(r, mesh, by_fit), r.width, r.height, 3);
    if (!thumb) pngs[i][1] = encode_png(colour_surface(r, mesh, by_q), r.width, r.height, 3);
  });
  *thumbnail_png = pngs.back()[0];
  struct Row {
    const SurfaceColouring& colouring;
    const char *label, *note;
  };
  const Row rows[2] = {{by_fit, "edge fit: signed distance to the edge, mm", "grey: no edge found"},
                       {by_q, "q_area of each triangle", ""}};
  std::ostringstream o;
  for (int k = 0; k < 2; ++k) {
    o << "<div class=\"surface-row\">\n";
    for (std::size_t v = 0; v < views.size(); ++v)
      o << "<figure>"
        << png_img(pngs[v][k], sizes[v][0], sizes[v][1],
                   std::string(views[v].name) + " view, " + rows[k].label, false,
                   "class=\"surface\"")
        << "<figcaption>" << views[v].name << "</figcaption></figure>\n";
    o << "<figure>"
      << colour_bar_svg(rows[k].colouring.map, rows[k].colouring.lo, rows[k].colouring.hi,
                        rows[k].label)
      << "<figcaption>" << rows[k].note << "</figcaption></figure></div>\n";
  }
  return o.str();
}

std::string blur_and_walls(const QcRunInfo& info) {
  std::ostringstream o;
  o << "<p id=\"blur\">Blur (PSF sigma): ";
  if (info.blur_sigma_mm) {
    const Vec3& b = *info.blur_sigma_mm;
    if (b.x == b.y && b.y == b.z)
      o << format_number(b.x) << " mm";
    else
      o << format_number(b.x) << ", " << format_number(b.y) << ", " << format_number(b.z)
        << " mm along the grid axes";
    o << (info.blur_estimated ? " (estimated from the image)" : " (given with --psf)");
  } else {
    o << "not measured by this run";
  }
  o << ".</p>\n<div id=\"walls\">Wall thickness: ";
  if (info.wall_thickness_mm.empty()) {
    o << "not measured by this run.</div>\n";
  } else {
    const double most =
        *std::max_element(info.wall_thickness_mm.begin(), info.wall_thickness_mm.end());
    o << "</div>\n"
      << one_series_histogram("wall thickness per vertex", "mm",
                              even_edges(0, std::max(most, 1e-3), 20), "walls",
                              info.wall_thickness_mm);
  }
  return o.str();
}

}  // namespace

void check_qc_directory(const std::string& directory) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path p = fs::absolute(directory, ec);
  if (fs::exists(p, ec) && !fs::is_directory(p, ec))
    throw IoError(directory + ": the QC directory exists and is not a directory");
  while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  if (!fs::is_directory(p, ec) || ::access(p.c_str(), W_OK | X_OK) != 0)
    throw IoError(directory + ": the QC directory cannot be written (" + p.string() +
                  " is not a writable directory)");
}

void write_qc_page(const std::string& directory, const Volume& volume, const Mesh& initial_mesh,
                   const ProtocolResult& result, const ScaleSpaceEdgeDetector& detector,
                   const QcRunInfo& info) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (!std::filesystem::is_directory(directory, ec))
    throw IoError(directory + ": cannot create the QC directory");
  // The page draws geometry only: the meshes as plain arrays, taken once.
  const TriangleSoup initial = initial_mesh.to_soup(), mesh = result.mesh.to_soup();
  auto clock = std::chrono::steady_clock::now();
  auto lap = [&clock] {  // seconds since the last lap, for the --verbose log
    const auto now = std::chrono::steady_clock::now();
    return std::chrono::duration<double>(now - std::exchange(clock, now)).count();
  };
  const EdgeFit fit = measure_edge_fit(mesh, detector, info.threads, kEdgeFitVertices);
  const double fit_s = lap();
  const TriangleMeasures before = measure_triangles(initial), after = measure_triangles(mesh);
  // The edge-fit range: twice the 95th percentile, at least a tenth of a voxel.
  const double fit_range = std::max(2 * fit.p95_abs_mm, 0.1 * detector.voxel_length_mm());
  const bool failed = info.exit_code != 0;

  std::ostringstream b;
  b << "<h1>refine-mesh QC: " << html_escape(info.name) << "</h1>\n<p id=\"exit-status\" class=\""
    << (failed ? "status-failed" : "status-ok") << "\" data-exit-code=\"" << info.exit_code
    << "\">Exit " << info.exit_code << ": " << html_escape(info.exit_status) << "</p>\n";
  b << "<h2>Warnings</h2>\n<ul id=\"warnings\" data-count=\"" << info.warnings.size() << "\">\n";
  for (const auto& w : info.warnings) b << "<li>" << html_escape(w) << "</li>\n";
  if (info.warnings.empty()) b << "<li>none</li>\n";
  b << "</ul>\n<h2>Inputs</h2>\n" << key_value_table(info.inputs);
  const auto& n = volume.size();
  b << "<p>Volume " << n[0] << " x " << n[1] << " x " << n[2] << " voxels of "
    << format_number(volume.spacing().x) << " x " << format_number(volume.spacing().y) << " x "
    << format_number(volume.spacing().z) << " mm; mesh " << initial.positions.size()
    << " vertices before, " << mesh.positions.size() << " after.</p>\n";
  b << "<details><summary>Parameters</summary>\n"
    << key_value_table(info.parameters) << "</details>\n";

  // Slices: through the mesh centre, then through the worst-fitting vertex, zoomed in.
  Vec3 lo = mesh.positions.front(), hi = lo;
  for (const auto& p : mesh.positions)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  const Vec3 centre = (lo + hi) * 0.5;
  const IntensityWindow window = window_near_surface(volume, mesh);
  std::vector<SliceRequest> requests;
  for (const char* plane : {"axial", "coronal", "sagittal"})
    requests.push_back({plane, centre[slice_axis(plane)], centre, 0, std::nullopt,
                        std::string("centre-") + plane, plane});
  const bool has_worst = fit.worst_vertex >= 0;
  const Vec3 worst = has_worst ? mesh.positions[fit.worst_vertex] : centre;
  if (has_worst)
    for (const char* plane : {"axial", "coronal", "sagittal"})
      requests.push_back({plane, worst[slice_axis(plane)], worst, 16 * volume.max_spacing(), worst,
                          std::string("worst-") + plane, std::string(plane) + " (zoomed)"});
  std::vector<std::string> figures(requests.size());
  parallel_for(requests.size(), info.threads, [&](std::size_t i) {
    figures[i] = slice_figure(volume, mesh, requests[i], window);
  });
  b << "<h2>Slices through the mesh centre</h2>\n<p>The mesh's contour in red.</p>\n";
  for (std::size_t i = 0; i < figures.size(); ++i) {
    if (i == 3)
      b << "<h2>Slices through the worst-fitting vertex</h2>\n<p>Vertex " << fit.worst_vertex
        << " (circled) at (" << format_number(worst.x) << ", " << format_number(worst.y) << ", "
        << format_number(worst.z) << ") mm lies "
        << format_number(fit.vertex_signed_mm[fit.worst_vertex])
        << " mm from the edge the detector finds from it.</p>\n";
    b << figures[i];
  }

  const double slices_s = lap();
  std::string thumbnail;
  b << "<h2>Surface</h2>\n"
    << surface_section(mesh, fit, fit_range, after, info.threads, &thumbnail);
  const double surface_s = lap();
  b << "<h2>Histograms</h2>\n<div id=\"histograms\">\n"
    << before_after_histogram("q_area per triangle", "q_area", even_edges(0, 1, 20), before.q_area,
                              after.q_area)
    << before_after_histogram("smallest angle per triangle", "degrees", even_edges(0, 60, 12),
                              before.min_angle_deg, after.min_angle_deg)
    << one_series_histogram("edge fit per vertex (values beyond the range in the end bins)",
                            "signed distance to the edge, mm (positive: edge outside the mesh)",
                            even_edges(-fit_range, fit_range, 20), "edge-fit",
                            fit.measured_signed_mm)
    << "</div>\n<p id=\"edge-fit\" data-mean-mm=\"" << fit.mean_abs_mm << "\">Edge fit: mean "
    << format_number(fit.mean_abs_mm) << " mm, 95th percentile " << format_number(fit.p95_abs_mm)
    << " mm from the edge over the vertices where the detector finds one, of "
    << fit.measured.size() << " searched from (evenly strided) out of " << mesh.positions.size()
    << "; statuses: " << edge_status_summary(fit.status)
    << ". In the surface pictures every other vertex shows its nearest searched one's value.</p>\n";
  b << "<h2>Blur and walls</h2>\n" << blur_and_walls(info);
  b << "<h2>Steps</h2>\n<p>" << html_escape(result.stop_reason) << "</p>\n"
    << step_table(result.rows);

  const double rest_s = lap();
  QcSummary s;
  s.name = info.name;
  s.exit_code = info.exit_code;
  s.exit_status = info.exit_status;
  s.vertices = static_cast<int>(mesh.positions.size());
  s.mean_q_area = result.final_quality.q_area.mean;
  s.min_angle_deg = result.final_quality.min_angle_deg.min;
  s.edge_fit_mean_mm = fit.mean_abs_mm;
  s.edge_fit_p95_mm = fit.p95_abs_mm;
  s.warnings = info.warnings;
  write_file_atomically(directory + "/thumbnail.png", [&](std::ostream& o) { o << thumbnail; });
  write_qc_summary(directory + "/summary.json", s);
  write_file_atomically(directory + "/index.html", [&](std::ostream& o) {
    o << html_page("refine-mesh QC: " + info.name, ".surface-row figure { margin-right: 0.3em; }\n",
                   b.str());
  });
  logger()->debug(
      "QC page: edge fit {:.3f} s, slices {:.3f} s, surface pictures {:.3f} s, histograms and "
      "tables {:.3f} s, writing {:.3f} s",
      fit_s, slices_s, surface_s, rest_s, lap());
}

}  // namespace refine
