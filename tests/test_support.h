#pragma once
// Shared helpers: scratch directories, running the executables, accuracy against the
// analytic truth.
#include <gtest/gtest.h>

#include <string>

#include "refine/mesh/mesh.h"
#include "refine/phantom/phantom.h"
#include "refine/protocol/protocol.h"

namespace refine::testing {

// A fresh empty directory under the system temp dir, unique per call; removed when the test
// process exits, unless the environment sets REFINE_KEEP_TEST_FILES.
std::string scratch_dir(const std::string& name);

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs one of the built executables (paths compiled in by tests/CMakeLists.txt) with the
// given argument string; stdout and stderr are captured together.
CommandResult run_refine_mesh(const std::string& args);
CommandResult run_command(const std::string& command_line);
CommandResult run_make_phantom(const std::string& args);
inline const char* refine_mesh_path() {
  return REFINE_MESH_BIN;
}

bool file_exists(const std::string& path);
std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);
// A gzip stream of `data` followed by `zeros` zero bytes (streamed: a gigabyte of zeros costs
// about a megabyte of memory).
std::string gzip(const std::string& data, std::size_t zeros = 0);

struct SurfaceError {
  double mean_abs = 0, max_abs = 0, signed_mean = 0;
};
// A clean icosphere (no deviation, jitter or flips): 2 subdivisions make 320 triangles.
TriangleSoup sphere_soup(const Vec3& centre, double radius, int subdivisions = 2);
// A double cone: `valence` vertices on a ring of `radius` in z = 0 (vertices 2..), joined to
// poles at z = +-height (vertices 0 and 1), which have that valence; outward facing.
TriangleSoup double_cone_soup(int valence, double radius = 10, double height = 12);
// A torus of `rings` rings of three vertices round its tube (centre line radius 10 mm, in the
// xy plane; vertex 3 i + j is ring i's j-th), outward. The tube's radius is `thin_radius` at
// ring 0 and grows to `radius` opposite it, so that a loop length can pick ring 0 alone.
TriangleSoup three_edge_torus(int rings, double radius, double thin_radius);

// A new vertex at `p` inside triangle f, which becomes the three triangles around it (the vertex
// has valence 3, the corners keep their order); returns the vertex's number.
int insert_vertex_in_triangle(TriangleSoup& soup, std::size_t f, const Vec3& p);

// Runs `read`, which must refuse `path` with an exception of type E whose message names it;
// returns the message (empty, and a test failure, where `read` accepts it).
template <class E, class Read>
std::string refusal_naming(const std::string& path, Read&& read) {
  try {
    read();
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
}

// Distances of the mesh vertices to the analytic surface (mm).

SurfaceError vertex_error(const Mesh& mesh, const Ellipsoid& truth);
SurfaceError vertex_error(const Mesh& mesh, const Torus& truth);
SurfaceError vertex_error(const TriangleSoup& mesh, const Ellipsoid& truth);

// The protocol on a phantom's first object from its poor initial mesh (deviation D), and
// what one ED step alone achieves from the same mesh (mean |d| to the truth, mm).
struct PhantomRun {
  ProtocolResult result;
  double ed_only_mean_abs = 0;
};
// `edge_from_input`: set the target edge length to the initial mesh's mean edge length.
PhantomRun run_protocol_on_phantom(const PhantomSpec& spec, double D, ProtocolParams params,
                                   bool edge_from_input = false);

// GoogleTest expectations on a protocol result: a valid closed genus-0 manifold without
// self-intersections, and no smoothing step that inverted a triangle.
void expect_sound(const ProtocolResult& r, const char* what, int genus = 0);

// The same on a triangle soup (a cut mended): valid, closed, uncrossed, with these components
// and this genus.
void expect_closed_uncrossed(const TriangleSoup& m, int components, int genus);

}  // namespace refine::testing
