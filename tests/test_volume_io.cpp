#include <gtest/gtest.h>
#include <sys/stat.h>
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
      for (int i = 0; i < 7; ++i) v.at(i, j, k) = static_cast<float>(i + 10 * j + 100 * k);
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
  const auto t0 = std::chrono::steady_clock::now();
  try {
    VolumeReadOptions o;
    o.max_voxels = max_voxels;
    read_volume(path, o);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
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
      for (int i = 0; i < 7; ++i) v.at(i, j, k) = static_cast<float>(i + 10 * j + 100 * k);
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
  bad.at(1, 2, 3) = std::nanf("");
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

std::string expect_refused(const std::string& path, const std::string& needle,
                           const VolumeReadOptions& o = {}) {
  try {
    read_volume(path, o);
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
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

TEST(VolumeIo, RejectsMalformedAsciiNrrd) {
  // ITK 5.2 smashes its stack on a long token (a data file of NUL bytes) and misreads others.
  const std::string dir = scratch_dir("ascii");
  const std::string head = "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n";
  write_text(dir + "/blank.nrrd", head + "\n" + std::string(20, ' ') + "\n");
  expect_refused(dir + "/blank.nrrd", "truncated");
  write_text(dir + "/nul.raw", std::string(4000, '\0'));
  write_text(dir + "/nul.nhdr", head + "data file: nul.raw\n");
  expect_refused(dir + "/nul.nhdr", "element 0 is");
  write_text(dir + "/word.nrrd", head + "\n1 2 3 4 five 6 7 8\n");
  expect_refused(dir + "/word.nrrd", "element 4 is 'five'");
  write_text(dir + "/long.nrrd", head + "\n1 2 3 " + std::string(500, '7') + " 5 6 7 8\n");
  expect_refused(dir + "/long.nrrd", "element 3 is");
  write_text(dir + "/nine.nrrd", head + "\n1 2 3 4 5 6 7 8 9\n");
  expect_refused(dir + "/nine.nrrd", "more values than the 8");
  write_text(dir + "/seven.nrrd", head + "\n1 2 3 4 5 6 7 \n\n\n\n\n\n");
  expect_refused(dir + "/seven.nrrd", "the data holds 7");
  write_text(dir + "/uchar.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: txt\n\n"
             "1 2 3 4 5 6 7 256\n");
  expect_refused(dir + "/uchar.nrrd", "element 7 is '256', not a value of type uchar");
  write_text(dir + "/nan.nrrd", head + "\n1 2 3 4 nan 6 7 8\n");
  expect_refused(dir + "/nan.nrrd", "voxel (0, 0, 1)");
  // A device as the data file never ends: refused before it is opened.
  write_text(dir + "/dev.nhdr", head + "data file: /dev/zero\n");
  VolumeReadOptions anywhere;
  anywhere.allow_data_file_anywhere = true;
  expect_refused(dir + "/dev.nhdr", "character device", anywhere);
}

TEST(VolumeIo, DetachedDataFilesMustBeRegularFilesBesideTheHeader) {
  const std::string dir = scratch_dir("detached"), elsewhere = scratch_dir("elsewhere");
  const Volume v = reference_volume();
  const std::string bytes(reinterpret_cast<const char*>(v.data().data()), v.data().size() * 4);
  std::filesystem::create_directories(dir + "/sub");
  write_text(dir + "/sub/v.raw", bytes);
  write_text(elsewhere + "/v.raw", bytes);
  std::filesystem::create_symlink(elsewhere + "/v.raw", dir + "/link.raw");
  ASSERT_EQ(::mkfifo((dir + "/fifo.raw").c_str(), 0600), 0);
  auto nhdr = [&](const std::string& name, const std::string& data_file) {
    write_text(dir + "/" + name,
               "NRRD0004\ntype: float\ndimension: 3\nsizes: 7 6 5\nencoding: raw\n"
               "endian: little\ndata file: " +
                   data_file + "\n");
    return dir + "/" + name;
  };
  auto mhd = [&](const std::string& name, const std::string& data_file) {
    write_text(dir + "/" + name,
               "ObjectType = Image\nNDims = 3\nDimSize = 7 6 5\nElementType = MET_FLOAT\n"
               "ElementDataFile = " +
                   data_file + "\n");
    return dir + "/" + name;
  };
  EXPECT_EQ(read_volume(nhdr("sub.nhdr", "sub/v.raw")).at(4, 3, 2), 234.0f);
  EXPECT_EQ(read_volume(mhd("sub.mhd", "sub/v.raw")).at(4, 3, 2), 234.0f);
  for (const auto& [name, file] : std::vector<std::pair<std::string, std::string>>{
           {"passwd", "/etc/passwd"},
           {"up", "../" + std::filesystem::path(elsewhere).filename().string() + "/v.raw"},
           {"abs", elsewhere + "/v.raw"},
           {"link", "link.raw"}}) {
    SCOPED_TRACE(name);
    expect_refused(nhdr(name + ".nhdr", file), "outside the header's directory");
    expect_refused(mhd(name + ".mhd", file), "outside the header's directory");
  }
  expect_refused(nhdr("fifo.nhdr", "fifo.raw"), "is a FIFO");
  expect_refused(mhd("fifo.mhd", "fifo.raw"), "is a FIFO");
  expect_refused(nhdr("dir.nhdr", "sub"), "is a directory");
  expect_refused(mhd("proc.mhd", "/proc/self/status"), "outside the header's directory");
  VolumeReadOptions anywhere;
  anywhere.allow_data_file_anywhere = true;
  EXPECT_EQ(read_volume(dir + "/link.nhdr", anywhere).at(4, 3, 2), 234.0f);
  EXPECT_EQ(read_volume(dir + "/abs.mhd", anywhere).at(4, 3, 2), 234.0f);
  expect_refused(dir + "/fifo.nhdr", "is a FIFO", anywhere);
  // The volume path itself.
  ASSERT_EQ(::mkfifo((dir + "/fifo.nrrd").c_str(), 0600), 0);
  expect_refused(dir + "/fifo.nrrd", "is a FIFO");
  expect_refused(dir + "/sub.nrrd", "no such file");
}

TEST(VolumeIo, CorruptOrOversizedCompressedStreamsAreRefused) {
  const std::string dir = scratch_dir("gz");
  const Volume v = reference_volume();
  const std::string bytes(reinterpret_cast<const char*>(v.data().data()), v.data().size() * 4);
  const std::string head =
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 7 6 5\nencoding: gzip\nendian: little\n\n";
  const std::string z = gzip(bytes);
  write_text(dir + "/ok.nrrd", head + z);
  EXPECT_EQ(read_volume(dir + "/ok.nrrd").at(4, 3, 2), 234.0f);
  // Cut inside the 8-byte trailer: every voxel is there, the stream is not complete.
  write_text(dir + "/cut.nrrd", head + z.substr(0, z.size() - 3));
  expect_refused(dir + "/cut.nrrd", "truncated");
  std::string crc = z;
  crc[crc.size() - 6] ^= 0x55;
  write_text(dir + "/crc.nrrd", head + crc);
  expect_refused(dir + "/crc.nrrd", "corrupt");
  // A NIfTI whose stream expands far beyond its header's size: refused after header + slack.
  write_volume(v, dir + "/v.nii");
  write_text(dir + "/bomb.nii.gz", gzip(read_text(dir + "/v.nii"), std::size_t{1} << 30));
  expect_refused(dir + "/bomb.nii.gz", "expands beyond");
}

TEST(VolumeIo, NonFiniteScalingAndVoxelsAreRefusedInEveryFormat) {
  const std::string dir = scratch_dir("nonfinite");
  const Volume v = reference_volume();
  write_volume(v, dir + "/v.nii");
  const std::string nii = read_text(dir + "/v.nii");
  auto with_float = [&](const std::string& name, std::size_t at, float value) {
    std::string t = nii;
    std::memcpy(t.data() + at, &value, 4);
    write_text(dir + "/" + name, t);
    return dir + "/" + name;
  };
  expect_refused(with_float("slope.nii", 112, std::nanf("")), "scl_slope");
  expect_refused(with_float("inter.nii", 116, INFINITY), "scl_inter");
  // Finite scaling that overflows float: caught on the scaled voxels.
  expect_refused(with_float("overflow.nii", 112, 3e38f), "voxel (2, 0, 0)");
  Volume bad = reference_volume();
  bad.at(1, 2, 3) = INFINITY;
  // ITK's NIfTI reader turns them into zeros without a word; MetaImage passes them on.
  for (const char* ext : {".mha", ".nii", ".nii.gz"}) {
    write_volume(bad, dir + "/inf" + ext);
    expect_refused(dir + "/inf" + ext, "voxel (1, 2, 3)");
  }
}

TEST(VolumeIo, MetaIoFailuresBecomeErrors) {
  // CompressedDataSize smaller than the stream: MetaIO reads zeros without a word.
  const std::string dir = scratch_dir("metaio");
  const Volume v = reference_volume();
  const std::string bytes(reinterpret_cast<const char*>(v.data().data()), v.data().size() * 4);
  const std::string z = gzip(bytes);
  auto mha = [&](const std::string& name, std::size_t declared) {
    write_text(dir + "/" + name,
               "ObjectType = Image\nNDims = 3\nDimSize = 7 6 5\nElementType = MET_FLOAT\n"
               "CompressedData = True\nCompressedDataSize = " +
                   std::to_string(declared) + "\nElementDataFile = LOCAL\n" + z);
    return dir + "/" + name;
  };
  EXPECT_EQ(read_volume(mha("ok.mha", z.size())).at(4, 3, 2), 234.0f);
  expect_refused(mha("small.mha", z.size() / 2), "smaller than the compressed stream");
  // Larger than the file: MetaIO prints "data not read completely" and returns zeros; the
  // message it prints becomes the error.
  expect_refused(mha("large.mha", 2 * z.size()), "data not read completely");
}

TEST(VolumeIo, OffsetsBeyondAnyFileAreRefused) {
  // Casting them to integers was undefined behaviour.
  const std::string dir = scratch_dir("offsets");
  write_text(dir + "/skip.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
             "byte skip: 1e300\n\n12345678");
  expect_refused(dir + "/skip.nrrd", "byte skip");
  write_text(dir + "/lines.nrrd",
             "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n"
             "line skip: 1e300\n\n1 2 3 4 5 6 7 8\n");
  expect_refused(dir + "/lines.nrrd", "line skip");
  write_volume(reference_volume(), dir + "/v.nii");
  std::string nii = read_text(dir + "/v.nii");
  const float far = 1e30f;
  std::memcpy(nii.data() + 108, &far, 4);
  write_text(dir + "/offset.nii", nii);
  expect_refused(dir + "/offset.nii", "vox_offset");
}

TEST(VolumeIo, TruncatedDicomSliceIsRefused) {
  const std::string dir = scratch_dir("dicom") + "/series";
  Volume v({7, 6, 5}, {0.7, 1.3, 2.5}, {0, 0, 0}, Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  std::fill(v.data().begin(), v.data().end(), 100.0f);
  write_dicom_series(v, dir);
  truncate_file(dir + "/slice00002.dcm", std::filesystem::file_size(dir + "/slice00002.dcm") - 30);
  expect_refused(dir, "slice00002.dcm': pixel data is truncated");
}
