// Where readers put a voxel in the world, checked against files that writers independent of
// refine-mesh and ITK made: NRRD headers written here by hand, NIfTI written by nibabel and
// by VTK, MetaImage and a legacy VTK mesh written by VTK (data/world/make_world_fixtures.py).
// A round trip through our own writer cannot catch an LPS/RAS or axis-order mistake made the
// same way in both directions; these can. Each file holds one bright voxel at index (3, 1, 2)
// of a 5 x 4 x 3 grid, and each test states its world point as computed by hand from the
// header and the format's convention (our world is LPS: RAS x and y change sign).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "refine/mesh/mesh_io.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

constexpr int kSize[3] = {5, 4, 3};
constexpr int kBright[3] = {3, 1, 2};

std::string fixture(const std::string& name) {
  return std::string(TESTS_DIR) + "/../data/world/" + name;
}

// The bright voxel is the volume's only maximum, at index (3, 1, 2), and its centre lies at
// `lps` (mm). Coordinates stored as float32 in the files: 1e-4 mm.
void expect_bright_voxel_at(const Volume& v, const Vec3& lps) {
  ASSERT_EQ(v.size(), (std::array<int, 3>{kSize[0], kSize[1], kSize[2]}));
  int brightest[3] = {-1, -1, -1};
  float max_value = -1;
  for (int k = 0; k < kSize[2]; ++k)
    for (int j = 0; j < kSize[1]; ++j)
      for (int i = 0; i < kSize[0]; ++i)
        if (v.at(i, j, k) > max_value) {
          max_value = v.at(i, j, k);
          brightest[0] = i, brightest[1] = j, brightest[2] = k;
        }
  EXPECT_EQ(max_value, 100.0f);
  EXPECT_EQ(brightest[0], kBright[0]);
  EXPECT_EQ(brightest[1], kBright[1]);
  EXPECT_EQ(brightest[2], kBright[2]);
  const Vec3 w = v.index_to_world({3.0, 1.0, 2.0});
  EXPECT_LE(norm(w - lps), 1e-4) << "voxel (3,1,2) at " << w.x << " " << w.y << " " << w.z;
  const Vec3 back = v.world_to_index(lps);
  EXPECT_LE(norm(back - Vec3{3.0, 1.0, 2.0}), 1e-4);
}

// A NRRD with the grid of data/world's nibabel_sform.nii (axis i along the second world axis
// 0.7 mm, j against the first 1.3 mm, k along the third 2.5 mm, origin (10, -20, 30)) in the
// given space, with raw little-endian or ASCII float data.
std::string nrrd(const std::string& space, const std::string& encoding) {
  std::ostringstream h;
  h << "NRRD0004\n# written by hand for test_world_space\ntype: float\ndimension: 3\n"
    << "space: " << space << "\nsizes: 5 4 3\n"
    << "space directions: (0,0.7,0) (-1.3,0,0) (0,0,2.5)\nkinds: domain domain domain\n"
    << "endian: little\nencoding: " << encoding << "\nspace origin: (10,-20,30)\n\n";
  for (int k = 0; k < kSize[2]; ++k)  // NRRD's first axis runs fastest
    for (int j = 0; j < kSize[1]; ++j)
      for (int i = 0; i < kSize[0]; ++i) {
        const float value = i == kBright[0] && j == kBright[1] && k == kBright[2] ? 100.0f : 0.0f;
        if (encoding == "ascii") {
          h << value << (i + 1 < kSize[0] ? " " : "\n");
        } else {
          char bytes[4];
          std::memcpy(bytes, &value, 4);  // little-endian hosts (x86-64, arm64)
          h.write(bytes, 4);
        }
      }
  return h.str();
}

// Voxel (3, 1, 2) of that grid: origin + 3 (0, 0.7, 0) + 1 (-1.3, 0, 0) + 2 (0, 0, 2.5).
const Vec3 kGridPoint{10 - 1.3, -20 + 2.1, 30 + 5.0};

}  // namespace

TEST(WorldSpace, HandWrittenNrrdInLps) {
  const std::string path = scratch_dir("world") + "/lps.nrrd";
  write_text(path, nrrd("left-posterior-superior", "raw"));
  expect_bright_voxel_at(read_volume(path), kGridPoint);  // LPS as written
}

TEST(WorldSpace, HandWrittenNrrdInRasIsTurnedToLps) {
  const std::string path = scratch_dir("world") + "/ras.nrrd";
  write_text(path, nrrd("right-anterior-superior", "raw"));
  expect_bright_voxel_at(read_volume(path), {-kGridPoint.x, -kGridPoint.y, kGridPoint.z});
}

// ASCII NRRD: ITK reads the header, refine-mesh the values and builds the geometry itself.
TEST(WorldSpace, HandWrittenAsciiNrrdInLpsAndRas) {
  const std::string dir = scratch_dir("world");
  write_text(dir + "/lps.nrrd", nrrd("left-posterior-superior", "ascii"));
  expect_bright_voxel_at(read_volume(dir + "/lps.nrrd"), kGridPoint);
  write_text(dir + "/ras.nrrd", nrrd("right-anterior-superior", "ascii"));
  expect_bright_voxel_at(read_volume(dir + "/ras.nrrd"),
                         {-kGridPoint.x, -kGridPoint.y, kGridPoint.z});
}

// nibabel, sform and qform both the RAS affine of the NRRD grid: RAS (8.7, -17.9, 35).
TEST(WorldSpace, NiftiWrittenByNibabelWithSform) {
  expect_bright_voxel_at(read_volume(fixture("nibabel_sform.nii")), {-8.7, 17.9, 35});
}

// nibabel, qform alone (sform_code 0): rotated 30 degrees about z, k flipped (qfac -1),
// voxel (0, 0, 0) at RAS (-5, 7, 12).
TEST(WorldSpace, NiftiWrittenByNibabelWithQformOnly) {
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const Vec3 ras{-5 + c * 0.7 * 3 - s * 1.3 * 1, 7 + s * 0.7 * 3 + c * 1.3 * 1, 12 - 2.5 * 2};
  expect_bright_voxel_at(read_volume(fixture("nibabel_qform.nii")), {-ras.x, -ras.y, ras.z});
}

// VTK's NIfTI writer, its qform and sform the same grid as nibabel_sform.nii.
TEST(WorldSpace, NiftiWrittenByVtk) {
  expect_bright_voxel_at(read_volume(fixture("vtk_nifti.nii")), {-8.7, 17.9, 35});
}

// VTK's MetaImage writer: Offset (-3, 4, 50), spacing (0.5, 0.25, 2), identity directions;
// MetaImage coordinates are LPS as ITK reads them.
TEST(WorldSpace, MetaImageWrittenByVtk) {
  expect_bright_voxel_at(read_volume(fixture("vtk_image.mha")),
                         {-3 + 0.5 * 3, 4 + 0.25 * 1, 50 + 2.0 * 2});
}

// A sphere VTK wrote in RAS around nibabel_sform.nii's bright voxel, tagged SPACE=RAS as
// Slicer tags its files: turned to LPS, its centre is where our Volume puts that voxel.
TEST(WorldSpace, RasMeshWrittenByVtkSurroundsTheVoxelInLps) {
  std::optional<CoordinateSpace> tag;
  TriangleSoup sphere = read_mesh(fixture("vtk_sphere_ras.vtk"), &tag);
  ASSERT_TRUE(tag.has_value());
  EXPECT_EQ(*tag, CoordinateSpace::RAS);
  convert_space(sphere.positions, *tag, CoordinateSpace::LPS);
  Vec3 centre{0, 0, 0};
  for (const Vec3& p : sphere.positions) centre = centre + p;
  centre = centre / static_cast<double>(sphere.positions.size());
  const Vec3 voxel = read_volume(fixture("nibabel_sform.nii")).index_to_world({3.0, 1.0, 2.0});
  EXPECT_LE(norm(centre - voxel), 1e-4);
  EXPECT_LE(norm(centre - Vec3{-8.7, 17.9, 35}), 1e-4);
  for (const Vec3& p : sphere.positions) EXPECT_NEAR(norm(p - voxel), 2.0, 1e-4);
}
