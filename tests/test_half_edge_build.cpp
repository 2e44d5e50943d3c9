// The half-edge mesh built from arrays (half_edge_build.h) is the one OpenMesh's add_face()
// builds, handle for handle: in order, out of order (fans that must be relinked), with holes,
// with several components, around fan poles, and where add_face refuses a triangle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "refine/core/errors.h"
#include "refine/mesh/half_edge_build.h"
#include "refine/mesh/mesh.h"
#include "test_support.h"

using namespace refine;

namespace {

// add_face, triangle by triangle: the triangles it took, and the first it refused (-1: none).
int add_faces(const TriangleSoup& soup, MeshKernel& m) {
  for (const Vec3& p : soup.positions) m.add_vertex(p);
  for (std::size_t f = 0; f < soup.triangles.size(); ++f) {
    const Triangle& t = soup.triangles[f];
    if (!m.add_face(VertexHandle(t[0]), VertexHandle(t[1]), VertexHandle(t[2])).is_valid())
      return static_cast<int>(f);
  }
  return -1;
}

// Returns the triangle add_face refused (-1: none).
int expect_same_connectivity(const TriangleSoup& soup, const std::string& what) {
  SCOPED_TRACE(what);
  MeshKernel reference;
  const int refused_by_add_face = add_faces(soup, reference);
  HalfEdgeArrays h;
  EXPECT_EQ(build_half_edges(soup.positions.size(), soup.triangles, soup.triangles.size(), h),
            refused_by_add_face);
  EXPECT_EQ(h.edges(), reference.n_edges());
  EXPECT_EQ(h.face_halfedge.size(), reference.n_faces());
  if (h.edges() != reference.n_edges() || h.face_halfedge.size() != reference.n_faces())
    return refused_by_add_face;
  int differences = 0;
  for (std::size_t i = 0; i < h.to_vertex.size(); ++i) {
    const HalfedgeHandle he(static_cast<int>(i));
    differences += h.to_vertex[i] != reference.to_vertex_handle(he).idx();
    differences += h.next[i] != reference.next_halfedge_handle(he).idx();
    differences += h.prev[i] != reference.prev_halfedge_handle(he).idx();
    differences += h.face[i] != reference.face_handle(he).idx();
  }
  for (std::size_t v = 0; v < soup.positions.size(); ++v)
    differences +=
        h.vertex_halfedge[v] != reference.halfedge_handle(VertexHandle(static_cast<int>(v))).idx();
  for (std::size_t f = 0; f < h.face_halfedge.size(); ++f)
    differences +=
        h.face_halfedge[f] != reference.halfedge_handle(FaceHandle(static_cast<int>(f))).idx();
  EXPECT_EQ(differences, 0);
  // The pipeline's mesh: from add_face below valence 256 (these spheres), from the arrays
  // above (the cones of valence 500).
  if (refused_by_add_face >= 0) {
    EXPECT_THROW(Mesh::from_soup(soup, "soup"), InvalidInput);
    return refused_by_add_face;
  }
  const Mesh m = Mesh::from_soup(soup, "soup");
  for (std::size_t v = 0; v < soup.positions.size(); ++v) {
    const VertexHandle vh(static_cast<int>(v));
    std::vector<int> ours, theirs;
    for (const auto w : m.vv_range(vh)) ours.push_back(w.idx());
    for (const auto w : reference.vv_range(vh)) theirs.push_back(w.idx());
    EXPECT_EQ(ours, theirs) << "one-ring of vertex " << v;
    if (ours != theirs) break;
  }
  for (std::size_t f = 0; f < soup.triangles.size(); ++f)
    EXPECT_EQ(m.triangle(f), soup.triangles[f]);
  return -1;
}

TriangleSoup shuffled(TriangleSoup m, unsigned seed) {
  std::mt19937 rng(seed);
  std::shuffle(m.triangles.begin(), m.triangles.end(), rng);
  return m;
}

TriangleSoup without_every(TriangleSoup m, int k) {
  TriangleSoup out{m.positions, {}};
  for (std::size_t f = 0; f < m.triangles.size(); ++f)
    if (f % k != 0) out.triangles.push_back(m.triangles[f]);
  return out;
}

}  // namespace

TEST(HalfEdgeBuild, IsAddFacesMeshHandleForHandle) {
  const TriangleSoup sphere = refine::testing::sphere_soup({1, 2, 3}, 5, 3);
  expect_same_connectivity(sphere, "sphere");
  for (const unsigned seed : {1u, 2u, 3u})
    expect_same_connectivity(shuffled(sphere, seed), "shuffled sphere");
  const TriangleSoup holed = without_every(sphere, 7);
  expect_same_connectivity(holed, "sphere with holes");
  for (const unsigned seed : {4u, 5u})
    expect_same_connectivity(shuffled(holed, seed), "shuffled sphere with holes");
  TriangleSoup two = sphere;
  append(two, refine::testing::sphere_soup({20, 0, 0}, 4, 2));
  expect_same_connectivity(shuffled(two, 6), "two spheres");
  expect_same_connectivity(refine::testing::double_cone_soup(500), "double cone");
  expect_same_connectivity(shuffled(refine::testing::double_cone_soup(500), 7),
                           "shuffled double cone");
  expect_same_connectivity(without_every(shuffled(refine::testing::double_cone_soup(500), 8), 5),
                           "shuffled double cone with gaps");
  TriangleSoup unused = sphere;
  unused.positions.push_back({100, 0, 0});
  expect_same_connectivity(unused, "an unused vertex");
}

TEST(HalfEdgeBuild, RefusesWhereAddFaceDoes) {
  TriangleSoup sphere = refine::testing::sphere_soup({0, 0, 0}, 5, 2);
  TriangleSoup flipped = sphere;
  std::swap(flipped.triangles[30][0], flipped.triangles[30][1]);  // its edges repeat directed
  EXPECT_GE(expect_same_connectivity(flipped, "a flipped triangle"), 0);
  TriangleSoup fin = sphere;  // a third triangle on an edge
  fin.positions.push_back({0, 0, 9});
  const Triangle t = fin.triangles[10];
  fin.triangles.push_back({t[1], t[0], static_cast<int>(fin.positions.size()) - 1});
  EXPECT_EQ(expect_same_connectivity(fin, "a fin"), static_cast<int>(fin.triangles.size()) - 1);
  TriangleSoup bowtie = sphere;  // two spheres joined at a vertex
  TriangleSoup other = refine::testing::sphere_soup({10, 0, 0}, 5, 2);
  for (Triangle& o : other.triangles)
    for (int& c : o) c = c == 0 ? 0 : c + static_cast<int>(sphere.positions.size());
  bowtie.positions.insert(bowtie.positions.end(), other.positions.begin(), other.positions.end());
  bowtie.triangles.insert(bowtie.triangles.end(), other.triangles.begin(), other.triangles.end());
  // The shared vertex is inside the first sphere once it is closed: a complex vertex.
  EXPECT_EQ(expect_same_connectivity(bowtie, "two spheres sharing a vertex"),
            static_cast<int>(sphere.triangles.size()));
  for (unsigned seed = 9; seed < 13; ++seed)
    expect_same_connectivity(shuffled(bowtie, seed), "shuffled bowtie");
}

// The pipeline's mesh names the first triangle it cannot take, whether OpenMesh would refuse
// it or a corner is out of range, as add_face one by one did.
TEST(HalfEdgeBuild, TheMeshNamesTheFirstTriangleItCannotTake) {
  const TriangleSoup sphere = refine::testing::sphere_soup({0, 0, 0}, 5, 2);
  auto message = [](const TriangleSoup& soup) {
    try {
      Mesh::from_soup(soup, "soup.ply");
    } catch (const InvalidInput& e) {
      return std::string(e.what());
    }
    return std::string("taken");
  };
  TriangleSoup bad_first = sphere;
  bad_first.triangles[0][1] = static_cast<int>(sphere.positions.size());
  EXPECT_EQ(message(bad_first), "soup.ply: triangle 0 has a bad index");
  TriangleSoup refused_then_bad = sphere;
  std::swap(refused_then_bad.triangles[30][0], refused_then_bad.triangles[30][1]);
  refused_then_bad.triangles[200][2] = -1;
  const std::string refused = message(refused_then_bad);
  EXPECT_NE(refused.find("soup.ply: triangle "), std::string::npos) << refused;
  EXPECT_NE(refused.find("non-manifold or inconsistently oriented"), std::string::npos) << refused;
  EXPECT_LT(std::stoi(refused.substr(refused.find("triangle ") + 9)), 200);  // before the bad one
  TriangleSoup bad_then_refused = sphere;
  bad_then_refused.triangles[5][0] = -7;
  std::swap(bad_then_refused.triangles[30][0], bad_then_refused.triangles[30][1]);
  EXPECT_EQ(message(bad_then_refused), "soup.ply: triangle 5 has a bad index");
  TriangleSoup repeated = sphere;
  repeated.triangles[40][2] = repeated.triangles[40][0];
  EXPECT_EQ(message(repeated),
            "soup.ply: triangle 40 makes the mesh a non-manifold or inconsistently oriented");
  EXPECT_EQ(message(sphere), "taken");
  // The same where the mesh is built from the arrays: a vertex with 256 triangles or more
  // before the first bad index (the two fans' triangles alternate: 600 of each).
  const TriangleSoup cone = refine::testing::double_cone_soup(600);
  EXPECT_EQ(message(cone), "taken");
  TriangleSoup cone_bad_first = cone;
  cone_bad_first.triangles[1100][2] = static_cast<int>(cone.positions.size());
  EXPECT_EQ(message(cone_bad_first), "soup.ply: triangle 1100 has a bad index");
  TriangleSoup cone_repeated = cone;
  cone_repeated.triangles[40][2] = cone_repeated.triangles[40][0];
  EXPECT_EQ(message(cone_repeated),
            "soup.ply: triangle 40 makes the mesh a non-manifold or inconsistently oriented");
  TriangleSoup cone_flipped_then_bad = cone;
  std::swap(cone_flipped_then_bad.triangles[30][1], cone_flipped_then_bad.triangles[30][2]);
  cone_flipped_then_bad.triangles[1150][0] = -1;
  const std::string flipped = message(cone_flipped_then_bad);
  EXPECT_NE(flipped.find("non-manifold or inconsistently oriented"), std::string::npos) << flipped;
  EXPECT_LT(std::stoi(flipped.substr(flipped.find("triangle ") + 9)), 1150);
}
