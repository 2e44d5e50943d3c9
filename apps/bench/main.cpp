// refine-bench: times the edge detector (and the whole protocol) on CT-sized phantoms and
// prints wall time and peak memory. Run on demand; not part of the test suite.
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>

#include "refine/ops/edge_detector.h"
#include "refine/phantom/phantom.h"
#include "refine/protocol/protocol.h"

using namespace refine;

namespace {
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"refine-bench: ED (and optionally the full protocol) on an N^3 CT-like phantom"};
  int n = 512, subdivisions = 7;
  bool protocol = false;
  std::vector<int> thread_counts{1, 2};
  app.add_option("--size", n, "Voxels per axis");
  app.add_option("--subdivisions", subdivisions, "Icosphere subdivisions (7: 163842 vertices)");
  app.add_option("--threads", thread_counts, "Thread counts to time");
  app.add_flag("--protocol", protocol, "Also time the full protocol to --quality 0.8");
  CLI11_PARSE(app, argc, argv);

  auto t0 = std::chrono::steady_clock::now();
  PhantomSpec spec;
  spec.size = {n, n, n};
  spec.background = 0;
  spec.psf_sigma_mm = 1;
  spec.noise_sigma = 5;
  spec.subsamples = 4;
  Ellipsoid e;
  e.centre = {(n - 1) / 2.0, (n - 1) / 2.0, (n - 1) / 2.0};
  e.semi_axes = {0.35 * n, 0.3 * n, 0.25 * n};
  e.intensity = 1000;
  spec.objects = {e};
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.subdivisions = subdivisions;
  ms.max_deviation_mm = 3;
  const Mesh initial = initial_mesh(e, ms);
  std::printf("phantom %d^3, %zu vertices: made in %.1f s, peak RSS %.0f MB\n", n,
              initial.positions.size(), seconds_since(t0), peak_rss_mb());
  std::printf("%-10s %8s %10s %8s %12s\n", "stage", "threads", "vertices", "wall s", "peak RSS MB");
  for (int threads : thread_counts) {
    EdgeDetectorParams ep;
    ep.max_distance_mm = 3;
    ep.threads = threads;
    const ScaleSpaceEdgeDetector ed(v, ep);
    Mesh m = initial;
    t0 = std::chrono::steady_clock::now();
    ed.apply(m);
    std::printf("%-10s %8d %10zu %8.2f %12.0f\n", "ED", threads, m.positions.size(),
                seconds_since(t0), peak_rss_mb());
    if (protocol) {
      ProtocolParams pp;
      pp.threads = threads;
      t0 = std::chrono::steady_clock::now();
      const auto r = run_protocol(initial, ed, pp);
      std::printf("%-10s %8d %10zu %8.2f %12.0f  (%s)\n", "protocol", threads,
                  r.mesh.positions.size(), seconds_since(t0), peak_rss_mb(), r.stop_reason.c_str());
    }
  }
  return 0;
}
