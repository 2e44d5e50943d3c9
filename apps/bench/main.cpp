// refine-bench: the whole refine-mesh run (read, ED, ES, S, write) on CT-like phantoms of
// 128^3, 256^3 and 512^3 voxels with ~13k, ~52k and ~207k-vertex initial meshes, one row per
// run, beside one full-volume ITK gradient-magnitude pass on the same volume (what a naive
// detector pays per scale). Each run is a child refine-mesh process, so its peak RSS is its
// own. Run on demand; not part of the test suite.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "child_process.h"
#include "ct_scene.h"
#include "itk_gradient_pass.h"
#include "refine/mesh/mesh_io.h"
#include "refine/volume/volume_io.h"

namespace fs = std::filesystem;
using namespace refine;

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The number after "key": inside the report's "seconds" object; -1 when absent.
double report_seconds(const std::string& report, const std::string& key) {
  const auto block = report.find("\"seconds\": {");
  if (block == std::string::npos) return -1;
  const auto at = report.find("\"" + key + "\": ", block);
  if (at == std::string::npos) return -1;
  return std::atof(report.c_str() + at + key.size() + 4);
}

fs::path own_directory() {
  return fs::read_symlink("/proc/self/exe").parent_path();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "refine-bench: wall time per stage and peak memory of refine-mesh on CT-like phantoms,\n"
      "against one full-volume ITK gradient-magnitude pass"};
  std::vector<int> sizes{128, 256, 512};
  std::vector<int> thread_counts{1, 2};
  std::string work_dir = (fs::temp_directory_path() / "refine-bench").string();
  bool ed_only = false, skip_itk = false;
  std::string itk_pass_volume;
  app.add_option("--sizes", sizes, "Volume sizes n (n^3 voxels of 1 mm)");
  app.add_option("--threads", thread_counts, "Thread counts to time");
  app.add_option("--work-dir", work_dir, "Where the phantoms and outputs go");
  app.add_flag("--ed-only", ed_only, "Time ED alone (--steps ED) instead of the protocol too");
  app.add_flag("--no-itk", skip_itk, "Skip the ITK full-volume pass");
  app.add_option("--itk-pass", itk_pass_volume, "(internal) time the ITK pass on this volume")
      ->group("");
  CLI11_PARSE(app, argc, argv);

  if (!itk_pass_volume.empty()) {  // the child side of the ITK measurement
    std::printf("%.6f\n", bench::time_itk_gradient_magnitude(itk_pass_volume, 1.0));
    return 0;
  }
  fs::create_directories(work_dir);
  const std::string refine_mesh = (own_directory() / "refine-mesh").string();
  const std::string self = fs::read_symlink("/proc/self/exe").string();

  std::printf("%-6s %8s %-8s %3s %7s %7s %7s %7s %7s %7s %8s %8s  %s\n", "volume", "vertices",
              "run", "thr", "read s", "ED s", "ES s", "S s", "meas s", "write s", "total s",
              "RSS MB", "result");
  for (int n : sizes) {
    const auto t0 = std::chrono::steady_clock::now();
    const bench::CtScene scene = bench::make_ct_scene(n, 3.0);
    const std::string tag = std::to_string(n);
    const std::string volume_path = work_dir + "/ct" + tag + ".nrrd";
    const std::string mesh_path = work_dir + "/ct" + tag + "-initial.ply";
    write_volume(scene.volume, volume_path, VoxelType::Int16);
    write_mesh(scene.initial, mesh_path, MeshWriteOptions{true});
    const std::size_t vertices = scene.initial.positions.size();
    std::fprintf(stderr, "phantom %d^3 with %zu vertices made in %.1f s\n", n, vertices,
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());

    double protocol_total = 0;
    for (const char* run : {"ED", "protocol"}) {
      const bool is_ed = std::string(run) == "ED";
      if (!is_ed && ed_only) continue;
      for (int threads : thread_counts) {
        const std::string report = work_dir + "/report.json";
        std::vector<std::string> args{refine_mesh,
                                      volume_path,
                                      mesh_path,
                                      "-o",
                                      work_dir + "/out.ply",
                                      "--binary",
                                      "--quality",
                                      "0.8",
                                      "--report",
                                      report,
                                      "--threads",
                                      std::to_string(threads),
                                      "--quiet"};
        if (is_ed) args.insert(args.end(), {"--steps", "ED"});
        fs::remove(report);
        const bench::ChildRun r = bench::run_child(args, work_dir + "/stdout.txt");
        const std::string text = slurp(report);
        auto sec = [&](const char* key) { return report_seconds(text, key); };
        std::printf("%-6s %8zu %-8s %3d %7.2f %7.2f %7.2f %7.2f %7.2f %7.2f %8.2f %8.0f  %s\n",
                    (tag + "^3").c_str(), vertices, run, threads,
                    sec("read_volume") + sec("read_mesh"), sec("edge_detection"), sec("edge_swap"),
                    sec("smoothing"), sec("measure"), sec("write_mesh"), r.wall_s, r.peak_rss_mb,
                    r.exit_code == 0   ? "target reached"
                    : r.exit_code == 3 ? "target not reached (exit 3)"
                                       : ("FAILED, exit " + std::to_string(r.exit_code)).c_str());
        std::fflush(stdout);
        if (!is_ed) protocol_total = r.wall_s;
      }
    }
    if (!skip_itk) {
      const std::string out = work_dir + "/itk.txt";
      const bench::ChildRun r = bench::run_child({self, "--itk-pass", volume_path}, out);
      const double itk_s = std::atof(slurp(out).c_str());
      std::printf("%-6s %8s %-8s %3s %7s %7.2f %7s %7s %7s %7s %8.2f %8.0f  ", (tag + "^3").c_str(),
                  "-", "ITK pass", "all", "-", itk_s, "-", "-", "-", "-", r.wall_s, r.peak_rss_mb);
      if (protocol_total > 0)
        std::printf("one GradientMagnitudeRecursiveGaussian (sigma 1); protocol / pass = %.2f\n",
                    protocol_total / itk_s);
      else
        std::printf("one GradientMagnitudeRecursiveGaussian (sigma 1)\n");
      std::fflush(stdout);
    }
  }
  return 0;
}
