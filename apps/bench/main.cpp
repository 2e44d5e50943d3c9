// refine-bench: the whole refine-mesh run (read, ED, ES, S, write) on CT-like phantoms of
// 128^3, 256^3 and 512^3 voxels with ~14k, ~55k and ~220k-vertex initial meshes, one row per
// run, beside one full-volume ITK gradient-magnitude pass on the same volume (what a naive
// detector pays per scale). Each run is a child refine-mesh process, so its peak RSS is its
// own. --remesh-and-threshold adds issue 15's remeshing and threshold-start rows; --scaling adds
// rows at a fixed volume with 4x more or fewer vertices and at a fixed mesh with the volume doubled
// per axis; --whole-body runs a 512 x 512 x 2000 16-bit volume instead of the cubes; --fan-pole
// times ED alone and two cycles of every step (with and without remeshing) on a double cone
// whose poles have the given valences; --fine-ct runs the
// 5M-triangle rows on the iso-surface of a CT of 0.5 mm voxels. Run on demand; not part of the test
// suite.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "child_process.h"
#include "ct_scene.h"
#include "fan_pole.h"
#include "itk_gradient_pass.h"
#include "refine/mesh/isosurface.h"
#include "refine/mesh/mesh_io.h"
#include "refine/volume/volume_io.h"
#include "sampler_bench.h"

namespace fs = std::filesystem;
using namespace refine;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// What the run ended with, from the report: vertices, components, mean q and min angle.
std::string outcome(const std::string& report) {
  auto number_after = [&](const std::string& key, std::size_t from) {
    const auto at = report.find("\"" + key + "\": ", from);
    return at == std::string::npos ? -1.0 : std::atof(report.c_str() + at + key.size() + 4);
  };
  const auto after = report.find("\"topology_after\"");
  const auto quality = report.find("\"quality_after\"");
  if (after == std::string::npos || quality == std::string::npos) return "";
  char line[160];
  std::snprintf(line, sizeof line, "; %.0f vertices, %.0f components, q %.4f, min angle %.1f",
                number_after("vertices", after), number_after("components", after),
                number_after("mean", report.find("\"q_area\"", quality)),
                number_after("min", report.find("\"min_angle_deg\"", quality)));
  return line;
}

// The number after "key": inside the report's "seconds" object; -1 when absent.
double report_seconds(const std::string& report, const std::string& key) {
  const auto block = report.find("\"seconds\": {");
  if (block == std::string::npos) return -1;
  const auto at = report.find("\"" + key + "\": ", block);
  if (at == std::string::npos) return -1;
  return std::atof(report.c_str() + at + key.size() + 4);
}

struct Bench {
  std::string work_dir, refine_mesh, self;
  std::vector<int> thread_counts;
  bool qc = false;           // also write the QC page (--qc) and report its time and size
  bool keep_inputs = false;  // leave the phantoms in work_dir (to profile a row by hand)

  struct Files {
    std::string volume, mesh, label;
    std::size_t vertices = 0;
  };

  // The volumes are up to 1 GB: each goes once its rows ran, unless kept.
  void done_with(const Files& f) const {
    if (!keep_inputs) fs::remove(f.volume);
  }

  Files make(int n, int level_shift) const {
    const std::string stem =
        work_dir + "/ct" + std::to_string(n) + "_" + std::to_string(level_shift);
    const auto t0 = std::chrono::steady_clock::now();
    return write(bench::make_ct_scene(n, 3.0, level_shift), std::to_string(n) + "^3", stem, t0);
  }

  Files make_whole_body() const {
    const auto t0 = std::chrono::steady_clock::now();
    return write(bench::make_whole_body_scene(512, 2000, 2, 3.0), "512x512x2000",
                 work_dir + "/ct512x512x2000", t0);
  }

  // The 5M-triangle rows' input: the iso-surface at 500 of the scene in an n^3 CT of 0.5 mm voxels
  // (all five objects), as marching tetrahedra make it.
  Files make_fine_ct(int n) const {
    const auto t0 = std::chrono::steady_clock::now();
    const Volume volume = bench::make_fine_ct_volume(n, 0.5);
    Files f;
    f.label = "iso" + std::to_string(n);
    const std::string stem = work_dir + "/fine" + std::to_string(n);
    f.volume = stem + ".nrrd";
    f.mesh = stem + "-iso.ply";
    write_volume(volume, f.volume, VoxelType::Int16);
    MeshWriteOptions binary;
    binary.binary = true;
    const TriangleSoup mesh = isosurface(volume, 500);
    write_mesh(mesh, f.mesh, binary);
    f.vertices = mesh.positions.size();
    std::fprintf(stderr,
                 "%d^3 CT of 0.5 mm voxels and its iso-surface (%zu triangles) made in %.1f s\n", n,
                 mesh.triangles.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return f;
  }

  // The paper's sphere phantom (100^3) with a double cone whose two poles have `valence`
  // triangles each.
  Files make_fan_pole(int valence) const {
    const auto t0 = std::chrono::steady_clock::now();
    const PhantomSpec spec = paper_sphere_spec();
    Files f;
    f.label = "fan" + std::to_string(valence);
    const std::string stem = work_dir + "/fan" + std::to_string(valence);
    f.volume = stem + ".nrrd";
    f.mesh = stem + "-initial.ply";
    write_volume(render_phantom(spec), f.volume, VoxelType::Float32);
    MeshWriteOptions binary;
    binary.binary = true;
    const TriangleSoup mesh = bench::make_fan_pole_mesh(spec.objects[0], valence);
    write_mesh(mesh, f.mesh, binary);
    f.vertices = mesh.positions.size();
    std::fprintf(stderr, "fan pole of valence %d made in %.1f s\n", valence,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return f;
  }

  Files write(const bench::CtScene& scene, const std::string& label, const std::string& stem,
              std::chrono::steady_clock::time_point t0) const {
    Files f;
    f.label = label;
    f.volume = stem + ".nrrd";
    f.mesh = stem + "-initial.ply";
    write_volume(scene.volume, f.volume, VoxelType::Int16);
    MeshWriteOptions binary;
    binary.binary = true;
    write_mesh(scene.initial, f.mesh, binary);
    f.vertices = scene.initial.n_vertices();
    std::fprintf(stderr, "phantom %s with %zu vertices made in %.1f s\n", f.label.c_str(),
                 f.vertices,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    return f;
  }

  // What a row runs: its name in the table, refine-mesh's options after the inputs, and
  // whether the initial mesh is one of the inputs (not for a start from a threshold).
  struct Run {
    const char* name;
    std::vector<std::string> options;
    bool with_mesh = true;
    const char* note = nullptr;  // printed instead of the outcome
  };
  static Run ed_alone() {
    return {"ED", {"--quality", "0.8", "--steps", "ED"}, true, "ED alone (--steps ED)"};
  }
  static Run protocol() { return {"protocol", {"--quality", "0.8"}}; }
  // A fan pole's rows past ED alone: two cycles of every step, without and with remeshing
  // (the cone never reaches a target, and every cycle costs about the same).
  static Run two_cycles() {
    return {
        "2 cycles", {"--quality", "0.8", "--max-cycles", "2"}, true, "paper protocol, 2 cycles"};
  }
  static Run two_remesh_cycles() {
    return {"2 RM cyc",
            {"--remesh", "--quality", "0.8", "--max-cycles", "2"},
            true,
            "--remesh, 2 cycles"};
  }
  // Issue 15's rows: remeshing to both targets, and a start from a threshold keeping every
  // connected surface (the scene's objects are 600-1400 over a background of 40).
  static Run remesh() { return {"remesh", {"--remesh", "--quality", "0.95", "--min-angle", "30"}}; }
  static Run threshold() {
    return {"thresh",
            {"--init-threshold", "500", "--init-components", "all", "--quality", "0.8"},
            false};
  }

  // One refine-mesh run per thread count; returns the last run's wall time.
  double run(const Files& f, const Run& what) const {
    double wall = 0;
    for (int threads : thread_counts) {
      const std::string report = work_dir + "/report.json";
      std::vector<std::string> args{refine_mesh, f.volume};
      if (what.with_mesh) args.push_back(f.mesh);
      args.insert(args.end(), {"-o", work_dir + "/out.ply", "--binary", "--report", report,
                               "--threads", std::to_string(threads), "--quiet"});
      args.insert(args.end(), what.options.begin(), what.options.end());
      const std::string qc_dir = work_dir + "/qc";
      if (qc) args.insert(args.end(), {"--qc", qc_dir});
      fs::remove(report);
      const bench::ChildRun r = bench::run_child(args, work_dir + "/stdout.txt");
      const std::string text = slurp(report);
      auto sec = [&](const char* key) { return report_seconds(text, key); };
      const std::string result = r.exit_code == 0   ? "target reached"
                                 : r.exit_code == 3 ? "target not reached (exit 3)"
                                                    : "FAILED, exit " + std::to_string(r.exit_code);
      std::printf("%-6s %8zu %-8s %3d %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %8.2f %8.0f  %s%s\n",
                  f.label.c_str(), f.vertices, what.name, threads,
                  sec("read_volume") + sec("read_mesh"), sec("edge_detection"), sec("edge_swap"),
                  sec("smoothing"), sec("measure"), sec("write_mesh"), r.wall_s, r.peak_rss_mb,
                  what.note ? what.note : result.c_str(), outcome(text).c_str());
      if (qc)
        std::printf("%-6s QC page written in %.2f s: index.html %.2f MB, %zu vertices\n",
                    f.label.c_str(), sec("write_qc"),
                    fs::exists(qc_dir + "/index.html")
                        ? static_cast<double>(fs::file_size(qc_dir + "/index.html")) / 1e6
                        : -1.0,
                    f.vertices);
      std::fflush(stdout);
      wall = r.wall_s;
    }
    return wall;
  }

  void itk_pass(const Files& f, double protocol_s) const {
    const std::string out = work_dir + "/itk.txt";
    const bench::ChildRun r = bench::run_child({self, "--itk-pass", f.volume}, out);
    const double itk_s = std::atof(slurp(out).c_str());
    std::printf("%-6s %8s %-8s %3s %7s %7.2f %7s %7s %7s %7s %8.2f %8.0f  ", f.label.c_str(), "-",
                "ITK pass", "all", "-", itk_s, "-", "-", "-", "-", r.wall_s, r.peak_rss_mb);
    std::printf("GradientMagnitudeRecursiveGaussian, sigma 1 mm, filter time in the ED column");
    if (protocol_s > 0) std::printf("; protocol total / filter = %.2f", protocol_s / itk_s);
    std::printf("\n");
    std::fflush(stdout);
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "refine-bench: wall time per stage and peak memory of refine-mesh on CT-like phantoms,\n"
      "against one full-volume ITK gradient-magnitude pass"};
  std::vector<int> sizes{128, 256, 512};
  Bench b;
  b.thread_counts = {1, 2};
  b.work_dir = (fs::temp_directory_path() / "refine-bench").string();
  bool ed_only = false, skip_itk = false, scaling = false, whole_body = false, issue15 = false;
  bool sampler_only = false;
  int fine_ct = 0;
  std::vector<int> fan_valences;
  std::string itk_pass_volume;
  app.add_option("--sizes", sizes, "Volume sizes n (n^3 voxels of 1 mm)");
  app.add_option("--threads", b.thread_counts, "Thread counts to time");
  app.add_option("--work-dir", b.work_dir, "Where the phantoms and outputs go");
  app.add_flag("--ed-only", ed_only, "Time ED alone (--steps ED), not the protocol");
  app.add_flag("--no-itk", skip_itk, "Skip the ITK full-volume pass");
  app.add_flag("--keep-inputs", b.keep_inputs,
               "Leave the volumes made in --work-dir beside their meshes (to run a row by hand)");
  app.add_flag("--qc", b.qc, "Also write the QC page (--qc) and report its time and size");
  app.add_flag("--scaling", scaling,
               "Also: 256^3 with 4x fewer and 4x more vertices; the 256^3 mesh in 128^3 and 512^3");
  app.add_flag("--remesh-and-threshold", issue15,
               "Also per size: --remesh --quality 0.95 --min-angle 30, and a start from "
               "--init-threshold 500 with --init-components all (the scene's five objects)");
  app.add_flag("--whole-body", whole_body,
               "Only the 512 x 512 x 2000 16-bit row (two copies of the scene stacked along z, "
               "~440k vertices), paper protocol; the bench process needs ~4 GB to make it");
  app.add_option(
         "--fan-pole", fan_valences,
         "Only a double cone in the 100^3 sphere phantom whose two poles have these valences "
         "(e.g. 16000 32000 64000 100000): ED alone, then two cycles of the paper protocol "
         "without and with --remesh (not with --ed-only); whether a step is quadratic in the "
         "valence")
      ->expected(1, -1)
      ->check(CLI::Range(3, 10000000));
  app.add_option("--fine-ct", fine_ct,
                 "Only ED alone and the paper protocol on the iso-surface of an n^3 CT of 0.5 mm "
                 "voxels holding the scene (about 10.4 n^2 triangles: 700 makes 5.09M); the bench "
                 "process needs ~3 GB to make it")
      ->check(CLI::Range(64, 1024));
  app.add_flag("--sampler", sampler_only,
               "Only the sampler's cost per sample at ED's scales (one thread, in this process)");
  app.add_option("--itk-pass", itk_pass_volume, "(internal) time the ITK pass on this volume")
      ->group("");
  CLI11_PARSE(app, argc, argv);

  if (!itk_pass_volume.empty()) {  // the child side of the ITK measurement
    std::printf("%.6f\n", bench::time_itk_gradient_magnitude(itk_pass_volume, 1.0));
    return 0;
  }
  if (sampler_only) {
    bench::time_sampler();
    return 0;
  }
  fs::create_directories(b.work_dir);
  const fs::path self = fs::read_symlink("/proc/self/exe");
  b.self = self.string();
  b.refine_mesh = (self.parent_path() / "refine-mesh").string();

  std::printf("%-6s %8s %-8s %3s %7s %7s %7s %7s %7s %7s %8s %8s  %s\n", "volume", "vertices",
              "run", "thr", "read s", "ED s", "ES s", "S s", "meas s", "write s", "total s",
              "RSS MB", "result");
  if (!fan_valences.empty()) {
    for (int valence : fan_valences) {
      const Bench::Files f = b.make_fan_pole(valence);
      b.run(f, Bench::ed_alone());
      if (ed_only) continue;
      b.run(f, Bench::two_cycles());
      b.run(f, Bench::two_remesh_cycles());
    }
    return 0;
  }
  if (fine_ct > 0) {
    const Bench::Files f = b.make_fine_ct(fine_ct);
    b.run(f, Bench::ed_alone());
    if (!ed_only) b.run(f, Bench::protocol());
    b.done_with(f);
    return 0;
  }
  if (whole_body) {
    const Bench::Files f = b.make_whole_body();
    b.run(f, ed_only ? Bench::ed_alone() : Bench::protocol());
    b.done_with(f);
    return 0;
  }
  for (int n : sizes) {
    const Bench::Files f = b.make(n, 0);
    b.run(f, Bench::ed_alone());
    const double protocol_s = ed_only ? 0 : b.run(f, Bench::protocol());
    if (issue15 && !ed_only) {
      b.run(f, Bench::remesh());
      b.run(f, Bench::threshold());
    }
    if (!skip_itk) b.itk_pass(f, protocol_s);
    b.done_with(f);
  }
  if (scaling && !ed_only) {
    std::printf("scaling: fixed 256^3 volume, vertices x4 per row; then a fixed mesh, volume x8\n");
    for (int shift : {-1, 1}) {
      const Bench::Files f = b.make(256, shift);
      b.run(f, Bench::protocol());
      b.done_with(f);
    }
    for (int n : {128, 512}) {  // the 256^3 mesh level (~52k vertices) at other volume sizes
      const Bench::Files f = b.make(n, n == 128 ? 1 : -1);
      b.run(f, Bench::protocol());
      b.done_with(f);
    }
  }
  return 0;
}
