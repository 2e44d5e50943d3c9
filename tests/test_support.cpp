#include "test_support.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/ops/remesh.h"
#include "refine/phantom/torus.h"

namespace refine::testing {

namespace {

// The scratch directories of this process, removed when it exits unless
// REFINE_KEEP_TEST_FILES is set (the fuzzers and tests/tools/malformed_memory.py --fixtures
// take their seeds from them): a full ctest run made some 150 of them.
class ScratchDirectories {
 public:
  ~ScratchDirectories() {
    const char* keep = std::getenv("REFINE_KEEP_TEST_FILES");
    // A forked child that exits normally must not take its parent's directories.
    if ((keep && *keep) || ::getpid() != owner_) return;
    std::error_code ec;
    for (const std::filesystem::path& d : made_) std::filesystem::remove_all(d, ec);
  }
  void add(const std::filesystem::path& d) {
    const std::lock_guard<std::mutex> lock(mutex_);
    made_.push_back(d);
  }

 private:
  std::mutex mutex_;
  std::vector<std::filesystem::path> made_;
  const pid_t owner_ = ::getpid();
};

}  // namespace

std::string scratch_dir(const std::string& name) {
  static std::atomic<int> counter{0};
  static ScratchDirectories made;
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("refine-test-" + std::to_string(::getpid()) + "-" + name + "-" + std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  made.add(dir);
  return dir.string();
}

namespace {
CommandResult run(const char* bin, const std::string& args) {
  const std::string cmd = std::string(bin) + " " + args + " 2>&1";
  CommandResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed");
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}
}  // namespace

CommandResult run_refine_mesh(const std::string& args) {
  return run(REFINE_MESH_BIN, args);
}
CommandResult run_make_phantom(const std::string& args) {
  return run(MAKE_PHANTOM_BIN, args);
}
CommandResult run_command(const std::string& command_line) {
  return run(command_line.c_str(), "");
}

std::string gzip(const std::string& data, std::size_t zeros) {
  z_stream zs{};
  deflateInit2(&zs, Z_BEST_SPEED, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::string out;
  std::vector<char> chunk(1 << 20);
  const std::string zero_block(1 << 20, '\0');
  auto pump = [&](const char* in, std::size_t n, int flush) {
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in));
    zs.avail_in = static_cast<uInt>(n);
    do {
      zs.next_out = reinterpret_cast<Bytef*>(chunk.data());
      zs.avail_out = static_cast<uInt>(chunk.size());
      deflate(&zs, flush);
      out.append(chunk.data(), chunk.size() - zs.avail_out);
    } while (zs.avail_out == 0);
  };
  pump(data.data(), data.size(), Z_NO_FLUSH);
  for (std::size_t left = zeros; left > 0;) {
    const std::size_t n = std::min(left, zero_block.size());
    pump(zero_block.data(), n, Z_NO_FLUSH);
    left -= n;
  }
  pump(nullptr, 0, Z_FINISH);
  deflateEnd(&zs);
  return out;
}

bool file_exists(const std::string& path) {
  return std::filesystem::exists(path);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

namespace {
template <typename Shape>
SurfaceError surface_error(const std::vector<Vec3>& positions, const Shape& truth) {
  SurfaceError e;
  for (const auto& p : positions) {
    const double d = signed_distance(truth, p);
    e.mean_abs += std::abs(d);
    e.signed_mean += d;
    e.max_abs = std::max(e.max_abs, std::abs(d));
  }
  const double n = static_cast<double>(positions.size());
  e.mean_abs /= n;
  e.signed_mean /= n;
  return e;
}
}  // namespace

SurfaceError vertex_error(const Mesh& mesh, const Ellipsoid& truth) {
  return surface_error(mesh.positions(), truth);
}
SurfaceError vertex_error(const Mesh& mesh, const Torus& truth) {
  return surface_error(mesh.positions(), truth);
}
TriangleSoup three_edge_torus(int rings, double radius, double thin_radius) {
  TriangleSoup s;
  for (int i = 0; i < rings; ++i) {
    const double u = 2 * M_PI * i / rings;
    const double r = thin_radius + (radius - thin_radius) * 0.5 * (1 - std::cos(u));
    for (int j = 0; j < 3; ++j) {
      const double v = 2 * M_PI * j / 3;
      s.positions.push_back({(10 + r * std::cos(v)) * std::cos(u),
                             (10 + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  }
  auto at = [rings](int i, int j) { return 3 * ((i + rings) % rings) + (j + 3) % 3; };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < 3; ++j) {
      s.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return s;
}

TriangleSoup double_cone_soup(int valence, double radius, double height) {
  TriangleSoup m;
  m.positions = {{0, 0, height}, {0, 0, -height}};
  for (int i = 0; i < valence; ++i) {
    const double a = 2 * M_PI * i / valence;
    m.positions.push_back({radius * std::cos(a), radius * std::sin(a), 0});
  }
  for (int i = 0; i < valence; ++i) {
    const int a = 2 + i, b = 2 + (i + 1) % valence;
    m.triangles.push_back({0, a, b});
    m.triangles.push_back({1, b, a});
  }
  return m;
}

TriangleSoup sphere_soup(const Vec3& centre, double radius, int subdivisions) {
  Ellipsoid e;
  e.centre = centre;
  e.semi_axes = {radius, radius, radius};
  InitialMeshSpec spec;
  spec.subdivisions = subdivisions;
  spec.max_deviation_mm = 0;
  spec.tangential_jitter = 0;
  spec.flip_fraction = 0;
  return initial_mesh(e, spec).to_soup();
}

SurfaceError vertex_error(const TriangleSoup& mesh, const Ellipsoid& truth) {
  return surface_error(mesh.positions, truth);
}

PhantomRun run_protocol_on_phantom(const PhantomSpec& spec, double D, ProtocolParams params,
                                   bool edge_from_input) {
  const Volume v = render_phantom(spec);
  InitialMeshSpec ms;
  ms.max_deviation_mm = D;
  const Mesh initial = initial_mesh(spec.objects[0], ms);
  EdgeDetectorParams ep;
  ep.max_distance_mm = D;
  const ScaleSpaceEdgeDetector ed(v, ep);
  Mesh ed_only = initial;
  ed.apply(ed_only);
  if (edge_from_input) params.target_edge_mm = mean_edge_length(initial);
  return {run_protocol(initial, ed, params), vertex_error(ed_only, spec.objects[0]).mean_abs};
}

void expect_closed_uncrossed(const TriangleSoup& m, int components, int genus) {
  EXPECT_NO_THROW(validate_mesh(m, "mended"));
  EXPECT_EQ(crossing_pairs(m).size(), 0u);
  const TopologySummary t = summarize_topology(m);
  EXPECT_EQ(t.components, components);
  EXPECT_EQ(t.genus, genus);
  EXPECT_EQ(t.boundary_loops, 0);
}

void expect_sound(const ProtocolResult& r, const char* what, int genus) {
  SCOPED_TRACE(what);
  EXPECT_NO_THROW(validate_mesh(r.mesh, what));
  const auto topo = summarize_topology(r.mesh);
  EXPECT_TRUE(topo.closed());
  EXPECT_EQ(topo.genus, genus);
  EXPECT_EQ(count_self_intersections(r.mesh), 0);
  for (const auto& row : r.rows)
    if (row.operation.rfind("S_", 0) == 0) {
      EXPECT_EQ(row.inverted, 0) << row.operation;
    }
}

int insert_vertex_in_triangle(TriangleSoup& soup, std::size_t f, const Vec3& p) {
  const Triangle t = soup.triangles[f];
  const int v = static_cast<int>(soup.positions.size());
  soup.positions.push_back(p);
  soup.triangles[f] = {t[0], t[1], v};
  soup.triangles.push_back({t[1], t[2], v});
  soup.triangles.push_back({t[2], t[0], v});
  return v;
}

}  // namespace refine::testing
