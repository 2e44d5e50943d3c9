// Topology control of the inside-mask before the iso-surface (issue 11): the mask's own
// topology figures, exact distances in mm, closing, opening and cavity filling.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "refine/core/errors.h"
#include "refine/mask/distance_transform.h"
#include "refine/mask/inside_mask.h"
#include "refine/mask/mask_components.h"
#include "refine/mask/mask_topology.h"
#include "refine/mask/morphology.h"
#include "refine/mask/topology_control.h"
#include "refine/mesh/isosurface.h"
#include "refine/mesh/mesh.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/topology.h"
#include "refine/protocol/mesh_from_scan.h"

using namespace refine;

namespace {

// An anisotropic grid with a non-zero origin: shapes are placed in world mm, so a radius in
// mm must become r / spacing_i voxels per axis.
Volume binary_volume(std::array<int, 3> size, Vec3 spacing, Vec3 origin,
                     const std::function<bool(const Vec3&)>& inside) {
  Volume v(size, spacing, origin, identity3());
  for (int k = 0; k < size[2]; ++k)
    for (int j = 0; j < size[1]; ++j)
      for (int i = 0; i < size[0]; ++i)
        v.data()[v.offset(i, j, k)] =
            inside(v.index_to_world({double(i), double(j), double(k)})) ? 100.0f : 0.0f;
  return v;
}

const Vec3 kSpacing{0.7, 0.9, 1.3};
const Vec3 kOrigin{-20.3, 11.0, 42.5};
// The centre of the grid below, in world mm.
const Vec3 kCentre{kOrigin.x + 0.7 * 35, kOrigin.y + 0.9 * 27, kOrigin.z + 1.3 * 19};

double distance(const Vec3& a, const Vec3& b) {
  return std::sqrt(dot(a - b, a - b));
}

// A ball of radius 9 mm with a wire loop (minor radius 0.9 mm) through it: the loop's part
// outside the ball is a handle, genus 1.
Volume ball_with_wire_handle() {
  return binary_volume({70, 54, 38}, kSpacing, kOrigin, [](const Vec3& p) {
    if (distance(p, kCentre) <= 9) return true;
    // The loop: a circle of radius 9 in the x-y plane, centred 9 mm beside the ball's centre.
    const Vec3 c{kCentre.x + 9, kCentre.y, kCentre.z};
    const double rho = std::hypot(p.x - c.x, p.y - c.y);
    return std::hypot(rho - 9, p.z - c.z) <= 0.9;
  });
}

// A ball of radius 10 mm drilled through along z by a hole of radius 1 mm: genus 1.
Volume drilled_ball() {
  return binary_volume({70, 54, 38}, kSpacing, kOrigin, [](const Vec3& p) {
    return distance(p, kCentre) <= 10 && std::hypot(p.x - kCentre.x, p.y - kCentre.y) > 1;
  });
}

// A hollow ball: wall from 6 to 10 mm.
Volume hollow_ball() {
  return binary_volume({70, 54, 38}, kSpacing, kOrigin, [](const Vec3& p) {
    const double r = distance(p, kCentre);
    return r <= 10 && r >= 6;
  });
}

InsideMask random_mask(std::array<int, 3> size, Vec3 spacing, std::uint64_t seed, int percent) {
  InsideMask m(size, spacing);
  for (auto& x : m.inside) {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    x = (seed >> 33) % 100 < static_cast<std::uint64_t>(percent);
  }
  return m;
}

void expect_topology(const InsideMask& m, int objects, int cavities, int genus) {
  const MaskTopology t = mask_topology(m, 1);
  EXPECT_EQ(t.objects, objects);
  EXPECT_EQ(t.cavities, cavities);
  EXPECT_EQ(t.surfaces, objects + cavities);
  EXPECT_EQ(t.genus, genus);
}

// The figures read from the mask must be those of the surface marching tetrahedra makes of it.
void expect_mask_topology_is_the_surfaces(const Volume& v, const InsideMask& m) {
  const MaskTopology t = mask_topology(m, 1);
  const TriangleSoup surface = isosurface(v, 0.5, false, m);
  const TopologySummary s = summarize_topology(surface);
  ASSERT_TRUE(s.closed());
  EXPECT_EQ(t.surfaces, s.components);
  EXPECT_EQ(t.genus, s.genus);
  EXPECT_EQ(2 * t.euler, s.euler_characteristic);
}

}  // namespace

TEST(MaskTopology, AgreesWithTheMarchingTetrahedraSurfaceOnRandomVoxels) {
  // Random voxels hold every kind of diagonal contact: a 6-, 18- or 26-neighbourhood, or a
  // wrong simplex count, gives other numbers than the surface has.
  for (int percent : {20, 50, 75}) {
    SCOPED_TRACE(percent);
    const InsideMask m = random_mask({13, 11, 9}, {0.8, 1.0, 1.7}, 99 + percent, percent);
    Volume v(m.size, m.spacing, {3, -4, 5}, identity3());
    for (std::size_t i = 0; i < m.inside.size(); ++i) v.data()[i] = m.inside[i];
    expect_mask_topology_is_the_surfaces(v, m);
    // A mask equal to the threshold's gives the very surface of the threshold.
    const TriangleSoup direct = isosurface(v, 0.5);
    const TriangleSoup masked = isosurface(v, 0.5, false, threshold_mask(v, 0.5, false));
    EXPECT_EQ(direct.positions.size(), masked.positions.size());
    EXPECT_EQ(direct.triangles, masked.triangles);
  }
}

TEST(MaskTopology, HollowBallIsTwoSurfacesOneCavityAndFillingLeavesTheOuterWall) {
  const Volume v = hollow_ball();
  InsideMask m = threshold_mask(v, 50, false);
  expect_topology(m, 1, 1, 0);
  const std::size_t inside_before = m.count_inside();
  const CavityCount filled = fill_cavities(m);
  EXPECT_EQ(filled.cavities, 1);
  EXPECT_EQ(m.count_inside(), inside_before + filled.voxels);
  // The inner ball of radius 6: 4/3 pi 6^3 mm^3 in voxels of 0.819 mm^3, within 5 %.
  EXPECT_NEAR(filled.voxels, 4.0 / 3 * M_PI * 216 / (0.7 * 0.9 * 1.3), 0.05 * 1105);
  expect_topology(m, 1, 0, 0);
  // One surface, and the inner wall is gone: every vertex lies near radius 10.
  const TriangleSoup surface = isosurface(v, 50, false, m);
  EXPECT_EQ(summarize_topology(surface).components, 1);
  double nearest = 1e9;
  for (const Vec3& p : surface.positions) nearest = std::min(nearest, distance(p, kCentre));
  EXPECT_GT(nearest, 8.5);
  expect_mask_topology_is_the_surfaces(v, m);
}

TEST(DistanceTransform, ExactInMillimetresOnAnisotropicSpacing) {
  const InsideMask m = random_mask({9, 7, 6}, {0.7, 1.9, 1.3}, 7, 4);
  for (bool to_inside : {true, false}) {
    const std::vector<float> d = squared_distance_mm(m, to_inside, 1);
    EXPECT_EQ(d, squared_distance_mm(m, to_inside, 2));
    for (int k = 0; k < 6; ++k)
      for (int j = 0; j < 7; ++j)
        for (int i = 0; i < 9; ++i) {
          double best = kFarSquaredMm;
          for (int c = 0; c < 6; ++c)
            for (int b = 0; b < 7; ++b)
              for (int a = 0; a < 9; ++a)
                if (bool(m.inside[m.offset(a, b, c)]) == to_inside)
                  best = std::min(best, std::pow(0.7 * (a - i), 2) + std::pow(1.9 * (b - j), 2) +
                                            std::pow(1.3 * (c - k), 2));
          EXPECT_NEAR(d[m.offset(i, j, k)], best, 1e-4 * (1 + best)) << i << " " << j << " " << k;
        }
  }
}

namespace {

// Dilation (`grow`) or erosion by a ball of r mm, voxel pair by voxel pair.
InsideMask brute_force(const InsideMask& m, double r, bool grow) {
  InsideMask out = m;
  const auto& n = m.size;
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        bool seen = false;  // a voxel of the other side (erosion) or inside (dilation) within r
        for (int c = 0; c < n[2] && !seen; ++c)
          for (int b = 0; b < n[1] && !seen; ++b)
            for (int a = 0; a < n[0] && !seen; ++a)
              seen = bool(m.inside[m.offset(a, b, c)]) == grow &&
                     std::pow(m.spacing.x * (a - i), 2) + std::pow(m.spacing.y * (b - j), 2) +
                             std::pow(m.spacing.z * (c - k), 2) <=
                         r * r * (1 + 1e-6);
        out.inside[out.offset(i, j, k)] = grow ? seen : !seen;
      }
  return out;
}

}  // namespace

TEST(Morphology, ClosingAndOpeningEqualTheirDefinitionByVoxelPairs) {
  // A random blob away from the border (so the work box is smaller than the grid) and random
  // voxels reaching it, on anisotropic spacing.
  InsideMask blob({17, 15, 12}, {0.7, 1.1, 1.6});
  const InsideMask noise = random_mask(blob.size, blob.spacing, 11, 50);
  for (int k = 3; k < 9; ++k)
    for (int j = 4; j < 11; ++j)
      for (int i = 5; i < 13; ++i)
        blob.inside[blob.offset(i, j, k)] = noise.inside[noise.offset(i, j, k)];
  for (const InsideMask& m : {blob, noise})
    for (double r : {1.2, 2.5}) {
      SCOPED_TRACE(r);
      InsideMask closed = m, opened = m;
      close_mask(closed, r, 2);
      open_mask(opened, r, 2);
      EXPECT_EQ(closed.inside, brute_force(brute_force(m, r, true), r, false).inside);
      EXPECT_EQ(opened.inside, brute_force(brute_force(m, r, false), r, true).inside);
    }
}

TEST(Morphology, ClosingFillsATunnelNarrowerThanItsDiameter) {
  const Volume v = drilled_ball();
  InsideMask m = threshold_mask(v, 50, false);
  expect_topology(m, 1, 0, 1);
  InsideMask narrow = m;
  close_mask(narrow, 0.5, 1);  // a 1 mm ball does not fill a 2 mm hole
  expect_topology(narrow, 1, 0, 1);
  const InsideMask before = m;
  const std::size_t changed = close_mask(m, 2, 1);
  EXPECT_EQ(m.count_inside(), before.count_inside() + changed);
  for (std::size_t i = 0; i < m.inside.size(); ++i)
    ASSERT_GE(m.inside[i], before.inside[i]) << "closing removed voxel " << i;
  expect_topology(m, 1, 0, 0);
  // The hole held about pi 1^2 x 20 mm^3; the closing adds about that, not a shell.
  EXPECT_LT(changed * 0.7 * 0.9 * 1.3, 2.0 * M_PI * 20);
  expect_mask_topology_is_the_surfaces(v, m);
}

TEST(Morphology, OpeningCutsAHandleThinnerThanItsDiameter) {
  const Volume v = ball_with_wire_handle();
  InsideMask m = threshold_mask(v, 50, false);
  expect_topology(m, 1, 0, 1);
  const InsideMask before = m;
  const std::size_t changed = open_mask(m, 1.5, 1);
  EXPECT_EQ(m.count_inside(), before.count_inside() - changed);
  for (std::size_t i = 0; i < m.inside.size(); ++i)
    ASSERT_LE(m.inside[i], before.inside[i]) << "opening added voxel " << i;
  expect_topology(m, 1, 0, 0);  // the ball stays; the wire is gone, not left in pieces
  expect_mask_topology_is_the_surfaces(v, m);
}

TEST(Morphology, SameMaskForAnyThreadCountAndMonotoneAtTheBorder) {
  InsideMask one = random_mask({40, 33, 27}, {0.6, 0.9, 1.4}, 3, 45);
  InsideMask two = one;
  const InsideMask original = one;
  close_mask(one, 1.7, 1);
  close_mask(two, 1.7, 2);
  EXPECT_EQ(one.inside, two.inside);
  const InsideMask closed = one;
  open_mask(one, 1.1, 1);
  open_mask(two, 1.1, 2);
  EXPECT_EQ(one.inside, two.inside);
  // Random voxels reach the border everywhere: beyond it is neither side, so closing still
  // only adds and opening only removes there.
  for (std::size_t i = 0; i < one.inside.size(); ++i) {
    ASSERT_GE(closed.inside[i], original.inside[i]) << i;
    ASSERT_LE(one.inside[i], closed.inside[i]) << i;
  }
  const MaskTopology a = mask_topology(one, 1), b = mask_topology(two, 2);
  EXPECT_EQ(a.euler, b.euler);
  EXPECT_EQ(a.genus, b.genus);
}

TEST(MeshFromScan, TopologyControlRemovesTheHandleAndReportsBothSides) {
  const Volume v = ball_with_wire_handle();
  ScanMeshParams sp;
  sp.threshold = 50;
  sp.target_edge_mm = 1.5;
  ScanMeshStats plain;
  const Mesh with_handle = mesh_from_threshold(v, sp, &plain);
  EXPECT_EQ(summarize_topology(with_handle).genus, 1);
  EXPECT_EQ(plain.topology.before.genus, 1);
  EXPECT_EQ(plain.topology.after.genus, 1);

  sp.topology.open_mm = 1.5;
  ScanMeshStats opened;
  const Mesh m = mesh_from_threshold(v, sp, &opened);
  ASSERT_NO_THROW(validate_mesh(m, "opened"));
  const TopologySummary t = summarize_topology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(opened.topology.before.genus, 1);
  EXPECT_EQ(opened.topology.after.genus, 0);
  EXPECT_GT(opened.topology.opened_voxels, 0u);
  // Nothing left after a large opening is an input error, not an empty mesh.
  sp.topology.open_mm = 30;
  EXPECT_THROW(mesh_from_threshold(v, sp), InvalidInput);
}
