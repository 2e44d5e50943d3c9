#include <gtest/gtest.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

// Anisotropic spacing, non-zero origin, flipped first axis and a rotation about z.
Volume reference_volume() {
  const double c = std::cos(0.3), s = std::sin(0.3);
  Mat3 d{{{-c, -s, 0}, {-s, c, 0}, {0, 0, 1}}};  // columns: flipped x, rotated
  Volume v({7, 6, 5}, {0.7, 1.3, 2.5}, {-40.5, 12.25, 301.0}, d);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 7; ++i)
        v.data()[v.offset(i, j, k)] = static_cast<float>(i + 10 * j + 100 * k);
  return v;
}

void expect_same_geometry(const Volume& a, const Volume& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int r = 0; r < 3; ++r) {
    EXPECT_NEAR(a.spacing()[r], b.spacing()[r], 1e-5);
    EXPECT_NEAR(a.origin()[r], b.origin()[r], 1e-4);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(a.direction()[r][c], b.direction()[r][c], 1e-5);
  }
  // A known voxel lands at the same world point, and holds the same value.
  const Vec3 wa = a.index_to_world({4, 3, 2}), wb = b.index_to_world({4, 3, 2});
  EXPECT_LE(norm(wa - wb), 1e-4);
  EXPECT_EQ(b.at(4, 3, 2), 234.0f);
  const Vec3 back = b.world_to_index(wa);
  EXPECT_NEAR(back.x, 4, 1e-5);
  EXPECT_NEAR(back.y, 3, 1e-5);
  EXPECT_NEAR(back.z, 2, 1e-5);
}

std::string reject(const std::string& path, std::uint64_t max_voxels = std::uint64_t{1} << 30) {
  VolumeReadOptions o;
  o.max_voxels = max_voxels;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string message =
      refine::testing::refusal_naming<std::runtime_error>(path, [&] { read_volume(path, o); });
  if (!message.empty()) {
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  }
  return message;
}

void truncate_file(const std::string& path, std::uintmax_t keep) {
  std::filesystem::resize_file(path, keep);
}

}  // namespace

TEST(VolumeIo, EveryFormatKeepsPhysicalSpace) {
  const Volume v = reference_volume();
  const std::string dir = scratch_dir("vol");
  for (const char* ext : {".nrrd", ".nii", ".nii.gz", ".mha"}) {
    const std::string path = dir + "/v" + ext;
    write_volume(v, path);
    SCOPED_TRACE(path);
    expect_same_geometry(v, read_volume(path));
  }
}

TEST(VolumeIo, DicomSeriesKeepsPhysicalSpace) {
  // DICOM holds right-handed grids only: anisotropic, rotated about z and tilted about x,
  // with a non-zero origin.
  const double c = std::cos(0.3), s = std::sin(0.3), ct = std::cos(0.2), st = std::sin(0.2);
  Mat3 d{{{c, -s * ct, s * st}, {s, c * ct, -c * st}, {0, st, ct}}};
  Volume v({7, 6, 5}, {0.7, 1.3, 2.5}, {-40.5, 12.25, 301.0}, d);
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 7; ++i)
        v.data()[v.offset(i, j, k)] = static_cast<float>(i + 10 * j + 100 * k);
  const std::string dir = scratch_dir("dicom") + "/series";
  write_dicom_series(v, dir);
  expect_same_geometry(v, read_volume(dir));
  // A flipped grid cannot be stored and says so instead of writing a mirrored series.
  EXPECT_THROW(write_dicom_series(reference_volume(), scratch_dir("dicom") + "/flipped"),
               InvalidInput);
}

TEST(VolumeIo, EmptyDirectoryIsNotADicomSeries) {
  const std::string dir = scratch_dir("dicom") + "/empty";
  std::filesystem::create_directories(dir);
  EXPECT_NE(reject(dir).find("no DICOM series"), std::string::npos);
}

TEST(VolumeIo, Int16VolumesReadAsFloat) {
  Volume v = reference_volume();
  const std::string path = scratch_dir("vol") + "/s.nrrd";
  write_volume(v, path, VoxelType::Int16);
  const Volume r = read_volume(path);
  EXPECT_EQ(r.at(6, 5, 4), 456.0f);
}

TEST(VolumeIo, DetachedHeadersAreRead) {
  const std::string dir = scratch_dir("vol");
  Volume v = reference_volume();
  std::ofstream raw(dir + "/v.raw", std::ios::binary);
  raw.write(reinterpret_cast<const char*>(v.data().data()), v.data().size() * 4);
  raw.close();
  write_text(dir + "/v.mhd",
             "ObjectType = Image\nNDims = 3\nDimSize = 7 6 5\nElementSpacing = 0.7 1.3 2.5\n"
             "Offset = 1 2 3\nElementType = MET_FLOAT\nElementDataFile = v.raw\n");
  EXPECT_EQ(read_volume(dir + "/v.mhd").at(4, 3, 2), 234.0f);
  write_text(dir + "/v.nhdr",
             "NRRD0004\ntype: float\ndimension: 3\nsizes: 7 6 5\nspacings: 0.7 1.3 2.5\n"
             "encoding: raw\nendian: little\ndata file: v.raw\n");
  EXPECT_EQ(read_volume(dir + "/v.nhdr").at(4, 3, 2), 234.0f);
}

TEST(VolumeIo, RejectsMalformedHeaders) {
  const std::string dir = scratch_dir("vol");
  const Volume v = reference_volume();

  // NaN in the NIfTI sform (ITK 5.2 aborts on it).
  write_volume(v, dir + "/nan_sform.nii");
  {
    std::fstream f(dir + "/nan_sform.nii", std::ios::in | std::ios::out | std::ios::binary);
    const float nan = std::nanf("");
    f.seekp(280);
    f.write(reinterpret_cast<const char*>(&nan), 4);
  }
  EXPECT_NE(reject(dir + "/nan_sform.nii").find("sform"), std::string::npos);

  // MetaImage NDims = -3 (ITK 5.2 loops forever).
  write_text(dir + "/ndims.mha",
             "ObjectType = Image\nNDims = -3\nDimSize = 2 2 2\n"
             "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n");
  EXPECT_NE(reject(dir + "/ndims.mha").find("NDims"), std::string::npos);

  // Truncated data reads as zeros in ITK 5.2.
  for (const char* ext : {".nii", ".mha", ".nrrd"}) {
    const std::string p = dir + "/trunc" + ext;
    write_volume(v, p);
    truncate_file(p, std::filesystem::file_size(p) - 40);
    EXPECT_NE(reject(p).find("truncated"), std::string::npos) << ext;
  }
  {
    // A .nii.gz whose compressed stream holds too few voxels.
    write_volume(v, dir + "/full.nii");
    const std::string full = read_text(dir + "/full.nii");
    gzFile gz = gzopen((dir + "/trunc.nii.gz").c_str(), "wb");
    gzwrite(gz, full.data(), static_cast<unsigned>(full.size() - 100));
    gzclose(gz);
    EXPECT_NE(reject(dir + "/trunc.nii.gz").find("truncated"), std::string::npos);
  }

  // A small header claiming 1400^3 voxels (ITK would allocate 11 GB).
  write_text(dir + "/huge.nrrd",
             "NRRD0004\ntype: float\ndimension: 3\nsizes: 1400 1400 1400\n"
             "encoding: raw\nendian: little\n\n" +
                 std::string(4000, 'x'));
  EXPECT_NE(reject(dir + "/huge.nrrd").find("cap"), std::string::npos);
  // Below the cap it is still refused, as truncated.
  EXPECT_NE(reject(dir + "/huge.nrrd", std::uint64_t{1} << 40).find("truncated"),
            std::string::npos);

  write_text(dir + "/4d.nrrd",
             "NRRD0004\ntype: float\ndimension: 4\nsizes: 3 2 2 2\n"
             "encoding: raw\n\n" +
                 std::string(96, '\0'));
  EXPECT_NE(reject(dir + "/4d.nrrd").find("3D"), std::string::npos);

  write_text(dir + "/zero_spacing.nrrd",
             "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\n"
             "spacings: 1 0 1\nencoding: raw\n\n" +
                 std::string(32, '\0'));
  reject(dir + "/zero_spacing.nrrd");

  write_text(dir + "/skew.nrrd",
             "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nspace: left-posterior-superior\n"
             "space directions: (1,0,0) (1,1,0) (0,0,1)\nencoding: raw\n\n" +
                 std::string(32, '\0'));
  // ITK's NRRD reader refuses non-orthogonal axes itself; our check backs up other formats.
  EXPECT_FALSE(reject(dir + "/skew.nrrd").empty());

  write_text(dir + "/rgb.mha",
             "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\n"
             "ElementNumberOfChannels = 3\nElementType = MET_UCHAR\n"
             "ElementDataFile = LOCAL\n" +
                 std::string(24, '\0'));
  EXPECT_NE(reject(dir + "/rgb.mha").find("components"), std::string::npos);

  Volume bad = reference_volume();
  bad.data()[bad.offset(1, 2, 3)] = std::nanf("");
  write_volume(bad, dir + "/nanvoxel.nrrd");
  EXPECT_NE(reject(dir + "/nanvoxel.nrrd").find("voxel (1, 2, 3)"), std::string::npos);

  reject(dir + "/missing.nrrd");
  write_text(dir + "/x.png", "not a volume");
  EXPECT_NE(reject(dir + "/x.png").find("unsupported"), std::string::npos);
  write_text(dir + "/garbage.nii", std::string(400, 'g'));
  reject(dir + "/garbage.nii");
}

namespace {

// The header of an ITK-written NRRD with `encoding: ascii` and the values as text.
std::string as_ascii_nrrd(const std::string& raw_nrrd, const Volume& v) {
  const std::string text = read_text(raw_nrrd);
  std::string header = text.substr(0, text.find("\n\n") + 1), out;
  std::istringstream lines(header);
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind("encoding:", 0) == 0) l = "encoding: ascii";
    if (l.rfind("endian:", 0) != 0) out += l + "\n";
  }
  out += "\n";
  for (float x : v.data()) out += std::to_string(x) + (out.size() % 7 ? " " : ",\n");
  return out;
}

}  // namespace

TEST(VolumeIo, AsciiNrrdIsReadByRefineMesh) {
  const std::string dir = scratch_dir("ascii");
  const Volume v = reference_volume();
  write_volume(v, dir + "/raw.nrrd");
  write_text(dir + "/a.nrrd", as_ascii_nrrd(dir + "/raw.nrrd", v));
  const Volume a = read_volume(dir + "/a.nrrd");
  expect_same_geometry(read_volume(dir + "/raw.nrrd"), a);
  EXPECT_EQ(a.data(), v.data());
  // Detached, after skipped lines.
  write_text(dir + "/a.txt", "comment\n1 2 3 4 5 6 7 -8\n");
  write_text(dir + "/a.nhdr",
             "NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nencoding: text\n"
             "line skip: 1\ndata file: a.txt\n");
  EXPECT_EQ(read_volume(dir + "/a.nhdr").at(1, 1, 1), -8.0f);
}
