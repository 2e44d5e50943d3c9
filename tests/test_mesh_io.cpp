#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "refine/core/errors.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/topology.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

TriangleSoup sample_mesh(int subdivisions = 2) {
  Ellipsoid e;
  e.centre = {-12.345678901234, 5.5, 100.25};
  e.semi_axes = {7, 5, 3};
  InitialMeshSpec s;
  s.subdivisions = subdivisions;
  s.max_deviation_mm = 0.3;
  s.tangential_jitter = 0.2;
  return initial_mesh(e, s).to_soup();
}

void expect_same(const TriangleSoup& a, const TriangleSoup& b, double tol) {
  ASSERT_EQ(a.positions.size(), b.positions.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    EXPECT_LE(norm(a.positions[i] - b.positions[i]), tol);
    // Exactly means bit for bit: signed zeros, and values whose difference squared underflows
    // (subnormals), count too.
    if (tol == 0)
      for (int k = 0; k < 3; ++k) {
        const double x = a.positions[i][k], y = b.positions[i][k];
        EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0)
            << "vertex " << i << " coordinate " << k << ": " << x << " vs " << y;
      }
  }
  if (tol == 0) {
    EXPECT_EQ(a.triangles, b.triangles);
  }
}

// read_mesh and validate_mesh must refuse `path`, naming it; returns the message.
std::string expect_rejected_file(const std::string& path) {
  return refine::testing::refusal_naming<InvalidInput>(path, [&] {
    TriangleSoup m = read_mesh(path);
    validate_mesh(m, path);
  });
}

std::string expect_rejected(const std::string& name, const std::string& content) {
  const std::string path = scratch_dir("bad") + "/" + name;
  write_text(path, content);
  return expect_rejected_file(path);
}

}  // namespace

TEST(MeshIo, AsciiFormatsRoundTripExactly) {
  TriangleSoup m = sample_mesh();
  // Values whose shortest text needs all 17 digits, an exponent, or is a subnormal.
  m.positions[0] = {0.1 + 0.2, -1.0 / 3.0, 123456789.123456789};
  m.positions[1] = {1e-300, -4.9e-324, 6.02214076e23};
  m.positions[2] = {-0.0, std::nextafter(1.0, 2.0), std::nextafter(-100.25, 0.0)};
  const std::string dir = scratch_dir("mesh");
  for (const char* ext : {".off", ".obj", ".ply", ".vtk"}) {
    const std::string path = dir + "/m" + ext;
    write_mesh(m, path);
    expect_same(m, read_mesh(path), 0.0);
  }
}

// Larger than the writer's 1 MB buffer: the text goes out in several pieces.
TEST(MeshIo, LargeAsciiMeshesRoundTripExactly) {
  const TriangleSoup m = sample_mesh(6);
  const std::string dir = scratch_dir("mesh");
  for (const char* ext : {".obj", ".ply"}) {
    const std::string path = dir + "/large" + ext;
    write_mesh(m, path);
    ASSERT_GT(std::filesystem::file_size(path), 2u << 20);
    expect_same(m, read_mesh(path), 0.0);
  }
}

TEST(MeshIo, BinaryPlyRoundTripsExactly) {
  const TriangleSoup m = sample_mesh();
  const std::string path = scratch_dir("mesh") + "/m.ply";
  MeshWriteOptions o;
  o.binary = true;
  write_mesh(m, path, o);
  expect_same(m, read_mesh(path), 0.0);
}

TEST(MeshIo, StlRoundTripsAndWeldsVertices) {
  const TriangleSoup m = sample_mesh();
  const std::string dir = scratch_dir("mesh");
  for (bool binary : {false, true}) {
    const std::string path = dir + (binary ? "/b.stl" : "/a.stl");
    MeshWriteOptions o;
    o.binary = binary;
    write_mesh(m, path, o);
    const TriangleSoup r = read_mesh(path);
    // Welding renumbers vertices, so compare corner by corner; binary STL is float32.
    ASSERT_EQ(r.triangles.size(), m.triangles.size());
    EXPECT_EQ(r.positions.size(), m.positions.size());
    const double tol = binary ? 2e-5 : 0.0;
    for (std::size_t f = 0; f < m.triangles.size(); ++f)
      for (int c = 0; c < 3; ++c)
        EXPECT_LE(norm(r.positions[r.triangles[f][c]] - m.positions[m.triangles[f][c]]), tol);
    EXPECT_NO_THROW(validate_mesh(r, path));
  }
}

TEST(MeshIo, PolygonsAreFanTriangulated) {
  const std::string path = scratch_dir("mesh") + "/cube.obj";
  write_text(path,
             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
             "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
  const TriangleSoup m = read_mesh(path);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_NO_THROW(validate_mesh(m, path));
  EXPECT_EQ(summarize_topology(m).genus, 0);
}

TEST(MeshIo, RejectsMalformedFiles) {
  expect_rejected("noend.ply",
                  "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  "property float z\nelement face 1\nproperty list uchar int vertex_indices\n");
  expect_rejected("huge.ply",
                  "ply\nformat binary_little_endian 1.0\nelement vertex 2147483648\nproperty "
                  "float x\nproperty float y\nproperty float z\nend_header\n");
  expect_rejected("huge.off", "OFF\n2147483648 2147483648 0\n0 0 0\n");
  const std::string tet = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n";
  expect_rejected("badindex.off", tet + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 7\n");
  expect_rejected("negative.off", tet + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 -1\n");
  expect_rejected("nan.off",
                  "OFF\n4 4 0\n0 0 0\n1 0 nan\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_rejected("flipped.off", tet + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 3 2\n");
  expect_rejected("degenerate.off",
                  "OFF\n4 4 0\n0 0 0\n1 0 0\n2 0 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_rejected("duplicate.off",
                  "OFF\n4 5 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                  "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n3 2 1 0\n");
  expect_rejected("short.off", tet + "3 0 2 1\n");
  expect_rejected("notoff.off", "PLY\n");
  expect_rejected("truncated.stl", "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n");
  // Three triangles on one edge: OpenMesh would silently split it.
  const std::string msg = expect_rejected("nonmanifold.off",
                                          "OFF\n5 6 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n"
                                          "3 0 1 2\n3 1 0 3\n3 0 1 4\n3 0 2 4\n3 1 4 2\n3 0 4 3\n");
  EXPECT_FALSE(msg.empty());
}

TEST(MeshChecks, NonManifoldVertexIsRejected) {
  // Two tetrahedra sharing one vertex: every edge is fine, the vertex is not.
  TriangleSoup m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3},
                 {0, 4, 5}, {0, 6, 4}, {0, 5, 6}, {4, 6, 5}};
  try {
    validate_mesh(m, "two-tets");
    FAIL() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("non-manifold vertex"), std::string::npos) << e.what();
  }
}

TEST(MeshChecks, DuplicateTrianglesAreNamedFromTheSmallestCorners) {
  TriangleSoup m = sphere_soup({1.5, -2, 30}, 10);
  const auto smallest = [](Triangle t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  // Two duplicates; the one of the smaller corners is added last, so that a scan in triangle
  // order would name the other.
  int small = 200, large = 7;
  if (smallest(m.triangles[large]) < smallest(m.triangles[small])) std::swap(small, large);
  const Triangle a = m.triangles[large], b = m.triangles[small];
  m.triangles.push_back(a);                   // 320, the same way
  m.triangles.push_back({b[0], b[2], b[1]});  // 321, reversed
  try {
    validate_mesh(m, "pillows");
    FAIL() << "accepted";
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("triangle 321 ("), std::string::npos) << what;
    EXPECT_NE(what.find("duplicates triangle " + std::to_string(small)), std::string::npos) << what;
  }
}

TEST(MeshChecks, AFlippedTriangleIsNamedAtItsSmallestRepeatedEdge) {
  TriangleSoup m = sphere_soup({1.5, -2, 30}, 10);
  std::swap(m.triangles[150][1], m.triangles[150][2]);
  // What a sort of every directed edge (from, to, triangle) would meet first.
  std::vector<std::array<int, 3>> edges;
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c)
      edges.push_back({m.triangles[f][c], m.triangles[f][(c + 1) % 3], static_cast<int>(f)});
  std::sort(edges.begin(), edges.end());
  std::size_t i = 1;
  while (edges[i][0] != edges[i - 1][0] || edges[i][1] != edges[i - 1][1]) ++i;
  const std::string expected = "edge (" + std::to_string(edges[i][0]) + ", " +
                               std::to_string(edges[i][1]) + ") of triangle " +
                               std::to_string(edges[i][2]) + " (";
  const std::string other = "runs the same way in triangle " + std::to_string(edges[i - 1][2]);
  try {
    validate_mesh(m, "flipped");
    FAIL() << "accepted";
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(expected), std::string::npos) << what << " / " << expected;
    EXPECT_NE(what.find(other), std::string::npos) << what;
  }
  // Closed, then with a hole: the boundary vertices are the hole's three corners.
  std::swap(m.triangles[150][1], m.triangles[150][2]);
  const VertexTriangles closed(m.triangles, m.positions.size());
  const std::vector<char> none = boundary_vertices(m.triangles, closed);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
  const Triangle hole = m.triangles[150];
  m.triangles.erase(m.triangles.begin() + 150);
  const std::vector<char> corners =
      boundary_vertices(m.triangles, VertexTriangles(m.triangles, m.positions.size()));
  EXPECT_EQ(std::count(corners.begin(), corners.end(), 1), 3);
  for (int c : hole) EXPECT_TRUE(corners[c]);
}

TEST(MeshChecks, TheHalfEdgeMeshsTopologyIsTheSoups) {
  // Two spheres, one with two holes (one of them two triangles wide), the other closed, and an
  // unused vertex.
  TriangleSoup m = sphere_soup({0, 0, 0}, 10);
  append(m, sphere_soup({40, 0, 0}, 5, 1));
  m.triangles.erase(m.triangles.begin() + 100);
  m.triangles.erase(m.triangles.begin() + 10, m.triangles.begin() + 12);
  m.positions.push_back({99, 99, 99});
  const Mesh mesh = Mesh::from_soup(m, "two spheres");
  const TopologySummary a = summarize_topology(m), b = summarize_topology(mesh);
  EXPECT_EQ(a.boundary_loops, 2);
  EXPECT_EQ(a.components, 2);
  EXPECT_EQ(b.vertices, a.vertices);
  EXPECT_EQ(b.edges, a.edges);
  EXPECT_EQ(b.triangles, a.triangles);
  EXPECT_EQ(b.boundary_edges, a.boundary_edges);
  EXPECT_EQ(b.boundary_loops, a.boundary_loops);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.euler_characteristic, a.euler_characteristic);
  EXPECT_EQ(b.genus, a.genus);
  int soup_count = 0, mesh_count = 0;
  EXPECT_EQ(vertex_components(mesh, &mesh_count), vertex_components(m, &soup_count));
  EXPECT_EQ(mesh_count, soup_count);
  EXPECT_EQ(soup_count, 3);  // the unused vertex is a component of its own
}

TEST(MeshChecks, SelfIntersectionCounter) {
  TriangleSoup m = sample_mesh();
  EXPECT_EQ(count_self_intersections(m), 0);
  // Push one vertex through the opposite side of the ellipsoid, well beyond it.
  const Vec3 centre{-12.345678901234, 5.5, 100.25};
  m.positions[0] = centre + (centre - m.positions[0]) * 1.5;
  EXPECT_GT(count_self_intersections(m), 0);
}

TEST(MeshChecks, UnreferencedVerticesAreDropped) {
  TriangleSoup m;
  m.positions = {{0, 0, 0}, {9, 9, 9}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 3, 2}, {0, 2, 4}, {0, 4, 3}, {2, 3, 4}};
  EXPECT_EQ(remove_unreferenced_vertices(m), 1);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_NO_THROW(validate_mesh(m, "tet"));
}

TEST(MeshIo, LegacyVtkReadsAndRejectsMalformed) {
  const std::string head = "# vtk DataFile Version 4.2\nmodel SPACE=LPS\nASCII\nDATASET POLYDATA\n";
  const std::string dir = scratch_dir("vtk");
  write_text(dir + "/tet.vtk",
             head +
                 "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                 "POLYGONS 4 16\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
                 "POINT_DATA 4\nSCALARS s float 1\nLOOKUP_TABLE default\n1 2 3 4\n");
  const TriangleSoup t = read_mesh(dir + "/tet.vtk");
  EXPECT_EQ(t.positions.size(), 4u);
  EXPECT_EQ(t.triangles.size(), 4u);
  EXPECT_NO_THROW(validate_mesh(t, "tet.vtk"));
  expect_rejected("grid.vtk", "# vtk DataFile Version 4.2\nx\nASCII\nDATASET STRUCTURED_POINTS\n");
  expect_rejected("huge.vtk", head + "POINTS 2147483648 float\n0 0 0\n");
  expect_rejected("badindex.vtk",
                  head + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 9\n");
  expect_rejected("short.vtk", head + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 2 8\n3 0 1 2\n");
  expect_rejected("binary_short.vtk",
                  "# vtk DataFile Version 4.2\nx\nBINARY\nDATASET POLYDATA\n"
                  "POINTS 100 float\nabc");
  expect_rejected("notvtk.vtk", "hello\n");
}

namespace {

std::string be32(std::int32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k)
    s[k] = static_cast<char>((static_cast<std::uint32_t>(v) >> (24 - 8 * k)) & 0xff);
  return s;
}

std::string be16(std::int16_t v) {
  return {static_cast<char>((v >> 8) & 0xff), static_cast<char>(v & 0xff)};
}

TriangleSoup read_valid(const std::string& name, const std::string& content) {
  const std::string path = scratch_dir("vtk") + "/" + name;
  write_text(path, content);
  TriangleSoup m = read_mesh(path);
  EXPECT_NO_THROW(validate_mesh(m, path)) << name;
  return m;
}

}  // namespace

TEST(MeshIo, LegacyVtkAsVtk9WritesIt) {
  // VTK 9.1: FIELD data before POINTS, with a METADATA block after an array (5.1).
  const TriangleSoup a =
      read_valid("field51.vtk",
                 "# vtk DataFile Version 5.1\nvtk output\nASCII\nDATASET POLYDATA\n"
                 "FIELD FieldData 2\nSPACE 1 1 string\nLPS\nStamp 2 1 double\n1.5 2.5\n"
                 "METADATA\nINFORMATION 0\n\nPOINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n\n"
                 "POLYGONS 5 12\nOFFSETS vtktypeint64\n0 3 6 9 12\n"
                 "CONNECTIVITY vtktypeint64\n0 2 1 0 1 3 0 3 2 1 2 3\n");
  EXPECT_EQ(a.triangles.size(), 4u);
  // Binary, with a string array (length-prefixed) and short points.
  std::string bin =
      "# vtk DataFile Version 4.2\nvtk output\nBINARY\nDATASET POLYDATA\n"
      "FIELD FieldData 1\nSPACE 1 1 string\n\xc3LPS\nPOINTS 4 short\n";
  for (int c : {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}) bin += be16(static_cast<std::int16_t>(c));
  bin += "\nPOLYGONS 4 16\n";
  for (int c : {3, 0, 2, 1, 3, 0, 1, 3, 3, 0, 3, 2, 3, 1, 2, 3}) bin += be32(c);
  const TriangleSoup b = read_valid("field42.vtk", bin + "\n");
  EXPECT_EQ(b.positions[3].z, 1.0);
  // Lowercase keywords, int and unsigned_char points.
  for (const char* type : {"int", "unsigned_char"}) {
    const TriangleSoup l = read_valid(
        std::string("lower_") + type + ".vtk",
        "# vtk DataFile Version 4.2\nx\nascii\ndataset polydata\npoints 4 " + std::string(type) +
            "\n0 0 0 1 0 0 0 1 0 0 0 1\npolygons 4 16\n"
            "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
    EXPECT_EQ(l.triangles.size(), 4u);
  }
  std::string uc =
      "# vtk DataFile Version 4.2\nx\nBINARY\nDATASET POLYDATA\nPOINTS 4 unsigned_char\n";
  for (int c : {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}) uc += static_cast<char>(c);
  uc += "\nPOLYGONS 4 16\n";
  for (int c : {3, 0, 2, 1, 3, 0, 1, 3, 3, 0, 3, 2, 3, 1, 2, 3}) uc += be32(c);
  EXPECT_EQ(read_valid("uchar.vtk", uc + "\n").positions[1].x, 1.0);
  // A tetrahedron as one strip starting with a zero-area turn (a repeated index): the turn
  // is dropped, the orientation still alternates by position.
  const TriangleSoup s = read_valid("strip.vtk",
                                    "# vtk DataFile Version 4.2\nx\nASCII\nDATASET POLYDATA\n"
                                    "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n"
                                    "TRIANGLE_STRIPS 1 8\n7 0 0 1 2 3 0 1\n");
  EXPECT_EQ(s.triangles.size(), 4u);
}

TEST(MeshIo, LegacyVtkRejectsHostileCells) {
  const std::string head =
      "# vtk DataFile Version 4.2\nm\nASCII\nDATASET POLYDATA\n"
      "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
  // A cell size of -1 wrapped around to 2^64 - 1 and read before the indices.
  EXPECT_NE(
      expect_rejected("minus1.vtk", head + "POLYGONS 2 8\n-1 0 2 1\n3 0 1 3\n").find("size -1"),
      std::string::npos);
  EXPECT_NE(expect_rejected("fraction.vtk", head + "POLYGONS 1 4\n3 0 2.5 1\n").find("2.5"),
            std::string::npos);
  const std::string head5 =
      "# vtk DataFile Version 5.1\nm\nASCII\nDATASET POLYDATA\n"
      "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
  const std::string conn = "CONNECTIVITY vtktypeint64\n0 2 1 0 1 3 0 3 2 1 2 3\n";
  EXPECT_NE(expect_rejected("backwards.vtk", head5 +
                                                 "POLYGONS 5 12\nOFFSETS vtktypeint64\n"
                                                 "0 3 12 0 12\n" +
                                                 conn)
                .find("backwards"),
            std::string::npos);
  // Found by fuzz_vtk: the first cell ran past the connectivity before the second offset
  // was seen to go backwards.
  EXPECT_NE(expect_rejected("overrun.vtk", head5 +
                                               "POLYGONS 5 12\nOFFSETS vtktypeint64\n"
                                               "0 31 2 0 12\n" +
                                               conn)
                .find("backwards"),
            std::string::npos);
  EXPECT_NE(expect_rejected("jump.vtk",
                            head5 + "POLYGONS 5 12\nOFFSETS vtktypeint64\n0 3 6 9 99\n" + conn)
                .find("last offset"),
            std::string::npos);
  EXPECT_NE(expect_rejected("start.vtk",
                            head5 + "POLYGONS 5 12\nOFFSETS vtktypeint64\n3 3 6 9 12\n" + conn)
                .find("first offset"),
            std::string::npos);
  // Counts that the rest of the file cannot hold, refused before any allocation.
  expect_rejected("manycells.vtk", head + "POLYGONS 4 2000000000\n3 0 2 1\n");
  expect_rejected("manybinary.vtk",
                  "# vtk DataFile Version 4.2\nm\nBINARY\nDATASET POLYDATA\n"
                  "POINTS 2147483647 float\n" +
                      std::string(64, 'x'));
  expect_rejected("field.vtk",
                  "# vtk DataFile Version 4.2\nm\nASCII\nDATASET POLYDATA\n"
                  "FIELD f 1\nA 1000000 1000000 float\n1 2 3\n");
  expect_rejected("type.vtk",
                  "# vtk DataFile Version 4.2\nm\nBINARY\nDATASET POLYDATA\n"
                  "POINTS 1 bit\n\x01\x02\x03\n");
}

TEST(MeshIo, PlyFloatIndicesMustBeIntegers) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar float vertex_indices\nend_header\n" +
      std::string(36, '\0') + "\x03";
  for (float f : {0.0f, 1.0f, 1e30f}) ply.append(reinterpret_cast<const char*>(&f), 4);
  EXPECT_NE(expect_rejected("float_index.ply", ply).find("not an integer"), std::string::npos);
}

// The binary reader decodes each property's type once (not per value) and names the face
// only for a message: the messages are those of a reader that looked everything up per value.
TEST(MeshIo, BinaryPlyErrorsNameTheTypeAndTheFace) {
  const std::string header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 2\n";
  std::string vertices(36, '\0');
  std::string face;
  face += '\x03';
  for (int i : {0, 1, 2}) face.append(reinterpret_cast<const char*>(&i), 4);
  const std::string list = "property list uchar int vertex_indices\nend_header\n";
  // Face 1 names vertex 7 of 3.
  std::string far = face;
  far += '\x03';
  const int big = 7;
  far.append(reinterpret_cast<const char*>(&big), 4);
  far.append(std::string(8, '\0'));
  const std::string out_of_range = expect_rejected("range.ply", header + list + vertices + far);
  EXPECT_NE(out_of_range.find("face 1: vertex index 7 is out of range [0, 3)"), std::string::npos)
      << out_of_range;
  const std::string truncated =
      expect_rejected("short.ply", header + list + vertices + face + face.substr(0, 5));
  EXPECT_NE(truncated.find("binary data ends early"), std::string::npos) << truncated;
  const std::string unknown = expect_rejected(
      "type.ply",
      header + "property list uchar int128 vertex_indices\nend_header\n" + vertices + face + face);
  EXPECT_NE(unknown.find("PLY property type 'int128' is unknown"), std::string::npos) << unknown;
  // Counts and values in other types: ushort counts, double coordinates, uint indices.
  std::string wide =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\n"
      "property double y\nproperty double z\nelement face 1\n"
      "property list ushort uint vertex_indices\nend_header\n";
  for (double c : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0})
    wide.append(reinterpret_cast<const char*>(&c), 8);
  const std::uint16_t three = 3;
  wide.append(reinterpret_cast<const char*>(&three), 2);
  for (std::uint32_t i : {0u, 1u, 2u}) wide.append(reinterpret_cast<const char*>(&i), 4);
  const std::string dir = scratch_dir("ply_types");
  write_text(dir + "/wide.ply", wide);
  const TriangleSoup m = read_mesh(dir + "/wide.ply");
  ASSERT_EQ(m.triangles.size(), 1u);
  EXPECT_EQ(m.positions[1].x, 1.0);
  EXPECT_EQ(m.positions[2].y, 1.0);
}

TEST(MeshIo, SparseOrPaddedFilesAreRefusedBeforeBeingReadWhole) {
  // A text header before 4 GB of holes: refused at the NUL after it, from the first 1 MB read
  // (read whole, the 4 GB and the copies of its one "line" ended in exit 4, out of memory).
  const std::string dir = scratch_dir("sparse");
  const std::string tet_off = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n";
  const std::vector<std::pair<std::string, std::string>> headers = {
      {"tet.off", tet_off},
      {"tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
      {"tet.stl", "solid x\n"},
      {"tet.vtk", "# vtk DataFile Version 4.2\nx\nASCII\nDATASET POLYDATA\n"},
      {"tet.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nend_header\n"}};
  for (const auto& [name, header] : headers) {
    write_text(dir + "/" + name, header);
    std::filesystem::resize_file(dir + "/" + name, std::uintmax_t{4} << 30);
    EXPECT_NE(expect_rejected_file(dir + "/" + name).find("NUL byte at offset"), std::string::npos);
  }
  // Binary data may hold NUL bytes, but not gigabytes beyond the elements the header declares.
  MeshWriteOptions binary;
  binary.binary = true;
  write_mesh(sample_mesh(), dir + "/padded.ply", binary);
  const auto size = std::filesystem::file_size(dir + "/padded.ply");
  std::filesystem::resize_file(dir + "/padded.ply", size + 17);
  EXPECT_NE(expect_rejected_file(dir + "/padded.ply").find("17 bytes follow the last element"),
            std::string::npos);
  std::filesystem::resize_file(dir + "/padded.ply", size + 2);  // a line end: harmless
  EXPECT_EQ(read_mesh(dir + "/padded.ply").triangles.size(), sample_mesh().triangles.size());
  // A binary header claiming a tetrahedron before 4 GB of holes: refused from the header's
  // counts once the first chunk is read (it was read whole first: 4.1 GB).
  write_text(dir + "/sparse_binary.ply",
             "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
             "property float y\nproperty float z\nelement face 4\n"
             "property list uchar int vertex_indices\nend_header\n");
  std::filesystem::resize_file(dir + "/sparse_binary.ply", std::uintmax_t{4} << 30);
  EXPECT_NE(expect_rejected_file(dir + "/sparse_binary.ply").find("its header's elements can hold"),
            std::string::npos);
}

TEST(MeshIo, OnlyRegularFilesAreRead) {
  const std::string dir = scratch_dir("fifo");
  ASSERT_EQ(::mkfifo((dir + "/fifo.off").c_str(), 0600), 0);  // nobody writes: open would block
  std::filesystem::create_directories(dir + "/dir.ply");
  std::filesystem::create_symlink("/dev/zero", dir + "/zero.stl");
  for (const auto& [name, kind] :
       std::vector<std::pair<std::string, std::string>>{{"fifo.off", "a FIFO"},
                                                        {"dir.ply", "a directory"},
                                                        {"zero.stl", "a character device"}}) {
    try {
      read_mesh(dir + "/" + name);
      ADD_FAILURE() << name << " was accepted";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), dir + "/" + name + ": is " + kind + ", not a regular file");
    }
  }
}

// ASCII PLY readers (CGAL's among them) stop at "nan": a PLY whose arrays hold NaN (the wall
// thickness where no wall was fitted) is written binary, one without stays ASCII.
TEST(MeshIo, PlyWithNaNArraysIsWrittenBinary) {
  const TriangleSoup m = sample_mesh();
  const std::string dir = scratch_dir("mesh");
  MeshWriteOptions o;
  o.vertex_arrays = {{"wall_thickness_mm", std::vector<double>(m.positions.size(), 2.0)}};
  write_mesh(m, dir + "/finite.ply", o);
  EXPECT_NE(read_text(dir + "/finite.ply").find("format ascii 1.0"), std::string::npos);
  o.vertex_arrays[0].values[3] = std::nan("");
  write_mesh(m, dir + "/nan.ply", o);
  EXPECT_NE(read_text(dir + "/nan.ply").find("format binary_little_endian 1.0"), std::string::npos);
  expect_same(m, read_mesh(dir + "/nan.ply"), 0.0);
}
