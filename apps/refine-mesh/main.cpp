// refine-mesh: reads a volume and an initial mesh, runs the ED/ES/S protocol (or --steps),
// writes the refined mesh. main() alone maps failures to exit codes; outputs are written only
// on success, atomically.
#include <unistd.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <new>
#include <optional>

#include "crossings_left.h"
#include "holes_left.h"
#include "input_mesh.h"
#include "options.h"
#include "output_arrays.h"
#include "progress.h"
#include "qc_index_command.h"
#include "refine/core/atomic_file.h"
#include "refine/core/errors.h"
#include "refine/core/log.h"
#include "refine/core/parallel.h"
#include "refine/core/sha256.h"
#include "refine/core/warning_capture.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/topology.h"
#include "refine/ops/remesh.h"
#include "refine/protocol/report.h"
#include "refine/qc/qc_page.h"
#include "refine/quality/quality.h"
#include "run_config.h"
#include "run_report.h"

namespace fs = std::filesystem;
using namespace refine;

namespace {

void log_blur_estimate(const BlurEstimate& b, const Volume& volume) {
  const Vec3& s = b.psf_sigma_mm;
  const double h = volume.max_spacing();
  if (b.from_walls)
    logger()->info(
        "blur estimated from {} thin-wall profiles (only {} of {} edge points are isolated step "
        "edges): PSF sigma {:.3g} mm ({:.3g} voxel lengths)",
        b.wall_profiles, b.used, b.candidates, s.x, s.x / h);
  else {
    // The standard error of PSF^2 carried to the PSF, d(psf) = d(psf^2) / (2 psf), where one
    // was estimated.
    std::string error;
    if (s.x > 0 || s.y > 0 || s.z > 0) {
      Vec3 e;
      for (int i = 0; i < 3; ++i) e[i] = s[i] > 0 ? b.standard_error_mm2[i] / (2 * s[i]) : 0;
      error = fmt::format("; standard error {:.2g}, {:.2g}, {:.2g} mm", e.x, e.y, e.z);
    }
    logger()->info(
        "blur estimated at {} of {} edge points: PSF sigma {:.3g}, {:.3g}, {:.3g} mm along the "
        "grid axes ({:.3g}, {:.3g}, {:.3g} voxel lengths{})",
        b.used, b.candidates, s.x, s.y, s.z, s.x / h, s.y / h, s.z / h, error);
  }
  if (!b.warning.empty())
    logger()->warn("blur estimate: {}; no PSF assumed there (give --psf if it is known)",
                   b.warning);
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

void check_output_path(const RunConfig& c, const std::string& path, const char* what) {
  if (same_file(path, c.volume_path) || same_file(path, c.mesh_path) ||
      (!c.init_labels_path.empty() && same_file(path, c.init_labels_path)))
    throw InvalidParameter(path + ": the " + std::string(what) +
                           " would overwrite an input; choose another path");
  const fs::path dir = fs::path(path).parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw IoError(path + ": directory " + dir.string() + " does not exist");
  // Checked before the work, not found after it: the directory must take a new file (the
  // output is written beside the target and renamed), and an existing target must be a
  // regular file. A symbolic link is replaced by the regular file, as mv would.
  if (::access(dir.empty() ? "." : dir.c_str(), W_OK | X_OK) != 0)
    throw IoError(path + ": directory " + (dir.empty() ? std::string(".") : dir.string()) +
                  " is not writable");
  const fs::file_status st = fs::symlink_status(path, ec);
  if (!ec && fs::exists(st) && !fs::is_regular_file(st) && !fs::is_symlink(st))
    throw IoError(path + ": exists and is not a regular file (a FIFO, device or directory)");
}

int run(const RunConfig& c) {
  auto log = logger();
  log->set_level(c.quiet ? spdlog::level::err
                         : (c.verbose ? spdlog::level::debug : spdlog::level::info));
  std::optional<WarningCapture> warnings;  // for the QC page: every warning of the run
  if (!c.qc_dir.empty()) warnings.emplace();
  // Fail on a bad output path before the expensive work.
  {
    const std::string ext = fs::path(c.output_path).extension().string();
    if (ext != ".off" && ext != ".obj" && ext != ".ply" && ext != ".stl" && ext != ".vtk" &&
        ext != ".vtp")
      throw InvalidParameter(
          c.output_path +
          ": unsupported output mesh format (use .vtk, .vtp, .ply, .stl, .obj or .off)");
  }
  check_output_path(c, c.output_path, "output mesh");
  if (!c.report_path.empty()) {
    check_output_path(c, c.report_path, "report");
    if (same_file(c.report_path, c.output_path))
      throw InvalidParameter(c.report_path + ": --report and -o name the same file");
  }
  if (!c.qc_dir.empty()) check_qc_directory(c.qc_dir);

  const auto t0 = std::chrono::steady_clock::now();
  auto since = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  };
  const Volume volume = read_volume(c.volume_path, c.volume_options);
  const double read_volume_s = since(t0);
  log->info(
      "volume {}: {} x {} x {} voxels, spacing {:.4g} x {:.4g} x {:.4g} mm, {} in memory "
      "({:.1f} MB)",
      c.volume_path, volume.size()[0], volume.size()[1], volume.size()[2], volume.spacing().x,
      volume.spacing().y, volume.spacing().z, voxel_type_name(volume.voxel_type()),
      volume.bytes() / 1e6);
  const auto t_mesh = std::chrono::steady_clock::now();
  InputMesh input = load_input_mesh(c, volume);
  const Mesh& mesh = input.mesh;
  const TopologySummary topo = summarize_topology(mesh);
  const double read_mesh_s = since(t_mesh);
  log->info("mesh {}: {} vertices, {} triangles, {} component(s), genus {}{}", input.name,
            topo.vertices, topo.triangles, topo.components, topo.genus,
            topo.closed() ? "" : ", open");

  EdgeDetectorParams ep = c.edge;
  ep.max_distance_mm = capture_distance_mm(c, volume);
  ProtocolParams pp = c.protocol;
  if (!c.steps.empty()) pp.explicit_steps = parse_steps(c.steps);
  const bool uses_rm = std::find(pp.explicit_steps.begin(), pp.explicit_steps.end(),
                                 Operation::Remesh) != pp.explicit_steps.end();
  if (c.remesh || uses_rm || input.from_scan) {
    pp.target_edge_mm = c.edge_length_mm > 0 ? c.edge_length_mm : input.default_edge_mm;
    if (!c.smoothing_given) pp.smoothing = SmoothingKind::Tangential;
    log->info("remeshing to edge length {:.4g} mm{}", pp.target_edge_mm,
              c.edge_length_mm > 0 ? ""
              : input.from_scan    ? " (2 voxel lengths)"
                                   : " (the input's mean)");
  }
  ScaleSpaceEdgeDetector detector(volume, ep);
  if (detector.volume_is_constant())
    throw InvalidInput(c.volume_path +
                       ": every voxel has the same value; there is no edge to find");
  if (ep.psf.automatic && ep.mode == EdgeMode::Accurate)  // paper mode uses no PSF
    log_blur_estimate(detector.estimate_blur(mesh), volume);
  log->debug("edge mode {}, D = {:.4g} mm, scales (mm):",
             ep.mode == EdgeMode::Paper ? "paper" : "accurate", ep.max_distance_mm);
  for (double s : detector.scales_mm(ep.max_distance_mm)) log->debug("  sigma {:.4g}", s);
  log->debug(
      "final sigma {:.4g} mm, psf {:.4g}, {:.4g}, {:.4g} mm, curvature correction {}, bias "
      "correction {}",
      detector.final_sigma_mm(), detector.psf_sigma_mm().x, detector.psf_sigma_mm().y,
      detector.psf_sigma_mm().z, ep.correct_curvature, ep.correct_bias);
  log->debug("target q_area {}, max cycles {}", pp.target_quality, pp.max_cycles);
  log->info("{} worker thread(s){}", effective_threads(c.threads),
            c.threads > 0 ? "" : " (the CPUs this process may use: affinity and cgroup quota)");

  if (!c.quiet) std::cout << table_header() << '\n';
  const auto t_protocol = std::chrono::steady_clock::now();
  Progress progress(c.quiet && c.progress == ProgressMode::Auto ? ProgressMode::None : c.progress,
                    "refine-mesh");
  // Explicit steps: the share done. Protocol: how far the mean quality (and min angle) have
  // come from the first row towards their targets.
  double q0 = -1, a0 = -1;
  std::size_t rows = 0;
  const RowCallback on_row = [&](const StepRow& row) {
    if (!c.quiet) std::cout << table_row(row) << std::endl;
    ++rows;
    if (q0 < 0) q0 = row.mean_q_area, a0 = row.min_angle_deg;
    double f = 0;
    if (!pp.explicit_steps.empty()) {
      f = static_cast<double>(rows - 1) / static_cast<double>(pp.explicit_steps.size());
    } else {
      f = std::clamp((row.mean_q_area - q0) / std::max(pp.target_quality - q0, 1e-9), 0.0, 1.0);
      if (pp.target_min_angle_deg > 0)
        f = std::min(
            f, std::clamp((row.min_angle_deg - a0) / std::max(pp.target_min_angle_deg - a0, 1e-9),
                          0.0, 1.0));
      f *= 0.99;  // done only when the protocol says so
    }
    progress.update(f, row.operation);
  };
  // The input's positions give each vertex's distance moved; the QC page draws the input mesh
  // itself, which otherwise goes once the protocol has its copy.
  const std::vector<Vec3> input_positions = mesh.positions();
  ProtocolResult result = c.qc_dir.empty()
                              ? run_protocol_releasing_input(input.mesh, detector, pp, on_row)
                              : run_protocol(mesh, detector, pp, on_row);
  if (!c.quiet) std::cout << table_footer(result) << std::endl;
  CrossingsLeft crossings;
  crossings.after_protocol = crossings.after = count_self_intersections(result.mesh);
  // Crossings the input brought that no step removed: cut out and the protocol run again
  // (not for an explicit step sequence, which is the request itself).
  bool remade = false;  // a second run on a mesh cut or filled between: not the input's vertices
  if (crossings.after > 0 && !c.strict && !c.keep_holes && pp.explicit_steps.empty()) {
    if (auto again = excise_crossings_left(result, crossings, c, volume, detector, pp, on_row)) {
      result = std::move(*again);
      remade = true;
      if (!c.quiet) std::cout << table_footer(result) << std::endl;
    }
  }
  // Holes the repair could not close on the input: filled on the refined mesh and the protocol
  // run again (not for an explicit step sequence either).
  HolesLeft holes;
  if (!c.strict && !c.keep_holes && pp.explicit_steps.empty()) {
    if (auto again = fill_holes_left(result, crossings, holes, c, volume, detector, pp, on_row)) {
      result = std::move(*again);
      remade = true;
      if (!c.quiet) std::cout << table_footer(result) << std::endl;
    }
  }
  progress.finish(result.target_reached ? "done" : "target not reached");
  for (const StepRow& row : result.rows)
    if (row.operation == "ED") log->debug("ED: {}", edge_status_summary(row.edge_status));

  // The output must be as valid as the input was; anything else is a bug, not a result.
  try {
    validate_mesh(result.mesh, "refined mesh");
  } catch (const InvalidInput& e) {
    throw NumericalError(std::string("internal check failed: ") + e.what());
  }
  if (crossings.after > input.self_intersections)
    log->warn("the refined mesh has {} crossing triangle pairs, the input {}", crossings.after,
              input.self_intersections);
  const TopologySummary& topo_after = result.final_topology;
  // Each handle cut (--cut-handles) takes one handle; those cut before the protocol (where the
  // input crossed itself through them) are not in `topo`'s genus already.
  const int handles_cut = result.mesh.handles_cut() - input.handles_cut_with_crossings;
  if (topo_after.genus != topo.genus - handles_cut || topo_after.components != topo.components)
    throw NumericalError("internal check failed: refinement changed the topology");
  if (handles_cut > 0)
    log->warn(
        "{} thin handle(s) cut (--cut-handles {}): genus {} -> {}; --cut-handles off "
        "keeps the topology",
        handles_cut, c.cut_handles_text, topo.genus, topo_after.genus);
  log->info(
      "refined mesh: {} vertices, {} triangles, {} component(s), genus {}; edges {:.4g} mm "
      "mean, {:.4g} to {:.4g} (input {:.4g} mean, {:.4g} to {:.4g})",
      topo_after.vertices, topo_after.triangles, topo_after.components, topo_after.genus,
      result.final_quality.edge_mm.mean, result.final_quality.edge_mm.min,
      result.final_quality.edge_mm.max, result.initial_quality.edge_mm.mean,
      result.initial_quality.edge_mm.min, result.initial_quality.edge_mm.max);

  const double protocol_s = since(t_protocol);
  const auto t_write = std::chrono::steady_clock::now();
  MeshWriteOptions wo;
  wo.binary = c.binary_output;
  wo.space = c.output_space;
  // After a cut the vertices are no longer the input's: no distance moved per vertex.
  add_output_arrays(wo, result.mesh, input_positions, detector, pp.target_edge_mm > 0 || remade,
                    c.threads);
  write_mesh(result.mesh, c.output_path, wo);
  const double write_mesh_s = since(t_write);
  ResolvedOptions resolved;
  resolved.mesh = input.name;
  resolved.max_distance_mm = ep.max_distance_mm;
  resolved.final_sigma_mm = detector.final_sigma_mm();
  resolved.edge_length_mm = pp.target_edge_mm;
  resolved.remesh = pp.target_edge_mm > 0;
  resolved.smoothing = pp.smoothing;
  const std::vector<double> scales = detector.scales_mm(ep.max_distance_mm);
  const int exit_code = result.target_reached ? kSuccess : kTargetNotReached;
  const char* written =
      pp.explicit_steps.empty() ? "the best mesh seen" : "the mesh after the last step";
  if (!result.target_reached)
    log->warn("target not reached ({}); {} was written", result.stop_reason, written);
  double write_qc_s = 0;
  if (!c.qc_dir.empty()) {
    const auto t_qc = std::chrono::steady_clock::now();
    QcRunInfo qc;
    qc.name = input.name;
    qc.inputs = {{"volume", c.volume_path}, {"mesh", input.name}, {"output", c.output_path}};
    qc.parameters = report_parameters_text(c, resolved, scales);
    qc.exit_code = exit_code;
    qc.exit_status =
        result.target_reached
            ? "success, the targets were reached (" + result.stop_reason + ")"
            : "target not reached (" + result.stop_reason + "); " + written + " was written";
    qc.warnings = warnings->messages();
    qc.threads = c.threads;
    qc.blur_sigma_mm = detector.psf_sigma_mm();
    qc.blur_estimated = detector.blur_estimate() && detector.blur_estimate()->warning.empty();
    for (const VertexHandle v : result.mesh.vertices())
      if (std::isfinite(result.mesh.wall_thickness_mm(v)))
        qc.wall_thickness_mm.push_back(result.mesh.wall_thickness_mm(v));
    write_qc_page(c.qc_dir, volume, mesh, result, detector, qc);
    write_qc_s = since(t_qc);
  }
  if (!c.report_path.empty()) {
    write_run_report(c, resolved, scales, input, result, crossings, holes, detector.blur_estimate(),
                     detector.psf_sigma_mm(),
                     {{"read_volume", read_volume_s},
                      {"read_mesh", read_mesh_s},
                      {"protocol", protocol_s},
                      {"write_mesh", write_mesh_s},
                      {"write_qc", write_qc_s},
                      {"total_before_report", since(t0)}});
  }
  const double secs = since(t0);
  log->debug(
      "seconds: read volume {:.3f}, read and check mesh {:.3f}, ED {:.3f}, ES {:.3f}, "
      "S {:.3f}, measure {:.3f}, write {:.3f}",
      read_volume_s, read_mesh_s, result.seconds.edge_detection, result.seconds.edge_swap,
      result.seconds.smoothing, result.seconds.measure, write_mesh_s);
  log->info("{} ({:.2f} s); wrote {}", result.stop_reason, secs, c.output_path);
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  // The operators allocate and free arrays of tens of MB per step (a guard round's grid, the
  // checks' edge lists). By default glibc maps each of those afresh and unmaps it on free, so
  // every step pays its page faults again; kept on the heap up to 32 MB (glibc's largest
  // threshold) and never trimmed, they are faulted in once. 512^3 paper protocol: 8.4-8.7 ->
  // 7.8 s, peak RSS 565 -> 574 MB.
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
#endif
  remove_temporary_files_on_signals();
  if (argc > 1 && std::string(argv[1]) == "qc-index") return run_qc_index(argc - 1, argv + 1);
  RunConfig config;
  if (const auto code = parse_command_line(argc, argv, config)) return *code;
  try {
    return run(config);
  } catch (const InvalidParameter& e) {
    std::cerr << "refine-mesh: " << e.what() << '\n';
    return kUsage;
  } catch (const InvalidInput& e) {
    std::cerr << "refine-mesh: " << e.what() << '\n';
    return kBadInput;
  } catch (const IoError& e) {
    std::cerr << "refine-mesh: " << e.what() << '\n';
    return kBadInput;
  } catch (const NumericalError& e) {
    std::cerr << "refine-mesh: " << e.what() << '\n';
    return kInternal;
  } catch (const std::bad_alloc&) {
    std::cerr << "refine-mesh: out of memory\n";
    return kInternal;
  } catch (const std::exception& e) {
    std::cerr << "refine-mesh: internal error: " << e.what() << '\n';
    return kInternal;
  }
}
