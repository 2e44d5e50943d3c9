#include <gtest/gtest.h>

#include <cmath>

#include "refine/core/sha256.h"
#include "refine/mesh/mesh.h"
#include "refine/quality/quality.h"

using namespace refine;

TEST(Quality, EquilateralIsOne) {
  const auto q = triangle_quality({0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0});
  EXPECT_NEAR(q.q_area, 1.0, 1e-12);
  EXPECT_NEAR(q.q_angle, 1.0, 1e-12);
  EXPECT_NEAR(q.q_length, 1.0, 1e-12);
  EXPECT_NEAR(q.min_angle_deg, 60.0, 1e-9);
}

TEST(Quality, DegenerateIsZero) {
  const auto q = triangle_quality({0, 0, 0}, {1, 0, 0}, {2, 0, 0});
  EXPECT_NEAR(q.q_area, 0.0, 1e-12);
  EXPECT_NEAR(q.min_angle_deg, 0.0, 1e-9);
  EXPECT_NEAR(q.max_angle_deg, 180.0, 1e-9);
}

TEST(Quality, RightIsoscelesIsSqrt3Over2) {
  const auto q = triangle_quality({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  EXPECT_NEAR(q.q_area, std::sqrt(3.0) / 2, 1e-12);  // 0.866
  EXPECT_NEAR(q.q_angle, 45.0 / 90.0, 1e-12);
  EXPECT_NEAR(q.q_length, 1 / std::sqrt(2.0), 1e-12);
}

TEST(Quality, InvariantToScaleAndPosition) {
  const auto a = triangle_quality({0, 0, 0}, {3, 0, 0}, {1, 2, 0});
  const auto b = triangle_quality({10, -5, 7}, {10 + 300, -5, 7}, {10 + 100, -5, 7 + 200});
  EXPECT_NEAR(a.q_area, b.q_area, 1e-12);
}

TEST(Quality, MeshStatisticsAndHistograms) {
  const Mesh m = Mesh::from_soup(
      {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}},
      "tetrahedron");
  const auto q = measure_quality(m);
  // Three right isosceles faces (0.866) and one equilateral (1).
  EXPECT_NEAR(q.q_area.mean, (3 * std::sqrt(3.0) / 2 + 1) / 4, 1e-12);
  EXPECT_NEAR(q.q_area.min, std::sqrt(3.0) / 2, 1e-12);
  EXPECT_EQ(q.q_area_histogram[8], 3);
  EXPECT_EQ(q.q_area_histogram[9], 1);
  EXPECT_EQ(q.valence_histogram.at(3), 4);
}

// The statistics of a larger mesh with deleted faces not yet collected: the same for any thread
// count, and those of the live faces only.
TEST(Quality, MeshStatisticsIgnoreThreadsAndDeletedFaces) {
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  const int n = 60;  // a wavy n x n grid of quads, two triangles each
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      p.push_back({i * 1.0, j * 1.1, std::sin(0.3 * i) * std::cos(0.2 * j)});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      t.push_back({a, a + 1, a + n + 2});
      t.push_back({a, a + n + 2, a + n + 1});
    }
  Mesh m = Mesh::from_soup({p, t}, "grid");
  const MeshQuality one = measure_quality(m, 1), three = measure_quality(m, 3);
  EXPECT_EQ(one.q_area.mean, three.q_area.mean);
  EXPECT_EQ(one.q_area.p5, three.q_area.p5);
  EXPECT_EQ(one.min_angle_deg.min, three.min_angle_deg.min);
  EXPECT_EQ(one.edge_mm.mean, three.edge_mm.mean);
  EXPECT_EQ(one.valence_histogram, three.valence_histogram);
  EXPECT_EQ(one.q_area_histogram, three.q_area_histogram);
  // A deleted face no longer counts.
  m.request_face_status();
  m.request_edge_status();
  m.request_vertex_status();
  m.delete_face(FaceHandle(0), false);
  const MeshQuality after = measure_quality(m, 2);
  int counted = 0;
  for (int c : after.q_area_histogram) counted += c;
  EXPECT_EQ(counted, 2 * n * n - 1);
}

// A row's figures are the full measurement's to the bit (the protocol compares them with the
// targets the operators test), for any thread count; deleted faces do not count.
TEST(Quality, RowFiguresAreTheFullMeasurementsOnes) {
  std::vector<Vec3> p;
  std::vector<Triangle> t;
  const int n = 40;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      p.push_back(
          {i * 1.0 + 0.3 * std::sin(1.7 * j), j * 0.9, std::sin(0.5 * i) * std::cos(0.4 * j)});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      t.push_back({a, a + 1, a + n + 2});
      t.push_back({a, a + n + 2, a + n + 1});
    }
  p[5] = p[4];  // a degenerate triangle: smallest angle 0
  Mesh m = Mesh::from_soup({p, t}, "grid");
  m.request_face_status();
  m.request_edge_status();
  m.request_vertex_status();
  m.delete_face(FaceHandle(100), false);
  const MeshQuality full = measure_quality(m, 2);
  for (const int threads : {1, 3}) {
    const RowQuality row = measure_row_quality(m, threads);
    EXPECT_EQ(row.mean_q_area, full.q_area.mean);
    EXPECT_EQ(row.min_q_area, full.q_area.min);
    EXPECT_EQ(row.mean_min_angle_deg, full.min_angle_deg.mean);
    EXPECT_EQ(row.min_angle_deg, full.min_angle_deg.min);
    EXPECT_EQ(row.mean_edge_mm, full.edge_mm.mean);
  }
  EXPECT_EQ(full.min_angle_deg.min, 0.0);
  for (const FaceHandle f : m.faces()) {
    const Triangle c = m.triangle(f);
    const Vec3 &a = m.position(c[0]), &b = m.position(c[1]), &d = m.position(c[2]);
    ASSERT_EQ(smallest_angle_deg(a, b, d), triangle_quality(a, b, d).min_angle_deg);
  }
}

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(refine::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(refine::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(refine::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(refine::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  // Around the padding's boundaries (one block or two for the length), from Python's hashlib.
  EXPECT_EQ(refine::sha256_hex(std::string(55, 'a')),
            "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  EXPECT_EQ(refine::sha256_hex(std::string(63, 'a')),
            "7d3e74a05d7db15bce4ad9ec0658ea98e3f06eeecf16b4c6fff2da457ddc2f34");
  EXPECT_EQ(refine::sha256_hex(std::string(64, 'a')),
            "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
  EXPECT_EQ(refine::sha256_hex(std::string(119, 'a')),
            "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb");
}

// Every length around the block size and its padding boundary, in both implementations
// (the CPU's SHA instructions where it has them, the portable rounds always).
TEST(Sha256, CpuInstructionsAgreeWithThePortableRounds) {
  std::string bytes;
  for (int n = 0; n < 300; ++n) {
    EXPECT_EQ(refine::sha256_hex(bytes), refine::sha256_hex(bytes, false)) << n << " bytes";
    bytes.push_back(static_cast<char>(n * 7));
  }
  EXPECT_EQ(refine::sha256_hex(std::string(1000000, 'a'), false),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}
