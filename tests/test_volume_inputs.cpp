// Hostile volume inputs (issue 13): what ITK 5.2 crashes on, blocks on or misreads, refused
// by refine-mesh's own checks with a message naming the file.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "refine/core/errors.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

// 7 x 6 x 5 voxels holding i + 10 j + 100 k.
Volume reference_volume() {
  Volume v({7, 6, 5}, {0.7, 1.3, 2.5}, {-40.5, 12.25, 301.0},
           Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 6; ++j)
      for (int i = 0; i < 7; ++i)
        v.data()[v.offset(i, j, k)] = static_cast<float>(i + 10 * j + 100 * k);
  return v;
}

std::string voxel_bytes(const Volume& v) {
  return std::string(reinterpret_cast<const char*>(v.data().data()), v.data().size() * 4);
}

// read_volume must throw, naming the file and holding `needle`.
std::string expect_refused(const std::string& path, const std::string& needle,
                           const VolumeReadOptions& o = {}) {
  const std::string message =
      refine::testing::refusal_naming<std::runtime_error>(path, [&] { read_volume(path, o); });
  if (!message.empty()) {
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
  return message;
}

}  // namespace

TEST(VolumeInputs, RejectsMalformedAsciiNrrd) {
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
  write_text(dir + "/big.nrrd",
             "NRRD0004\ntype: double\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n"
             "1 2 3 4 5 6 1e300 8\n");
  expect_refused(dir + "/big.nrrd", "element 6 is '1e300'");
  write_text(dir + "/nan.nrrd", head + "\n1 2 3 4 nan 6 7 8\n");
  expect_refused(dir + "/nan.nrrd", "voxel (0, 0, 1)");
  // A device as the data file never ends: refused before it is opened.
  write_text(dir + "/dev.nhdr", head + "data file: /dev/zero\n");
  VolumeReadOptions anywhere;
  anywhere.allow_data_file_anywhere = true;
  expect_refused(dir + "/dev.nhdr", "character device", anywhere);
}

TEST(VolumeInputs, DetachedDataFilesMustBeRegularFilesBesideTheHeader) {
  const std::string dir = scratch_dir("detached"), elsewhere = scratch_dir("elsewhere");
  const Volume v = reference_volume();
  const std::string bytes = voxel_bytes(v);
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

TEST(VolumeInputs, CorruptOrOversizedCompressedStreamsAreRefused) {
  const std::string dir = scratch_dir("gz");
  const Volume v = reference_volume();
  const std::string bytes = voxel_bytes(v);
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

TEST(VolumeInputs, NonFiniteScalingAndVoxelsAreRefusedInEveryFormat) {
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
  bad.data()[bad.offset(1, 2, 3)] = INFINITY;
  // ITK's NIfTI reader turns them into zeros without a word; MetaImage passes them on.
  for (const char* ext : {".mha", ".nii", ".nii.gz"}) {
    write_volume(bad, dir + "/inf" + ext);
    expect_refused(dir + "/inf" + ext, "voxel (1, 2, 3)");
  }
}

TEST(VolumeInputs, MetaIoFailuresBecomeErrors) {
  // CompressedDataSize smaller than the stream: MetaIO reads zeros without a word.
  const std::string dir = scratch_dir("metaio");
  const Volume v = reference_volume();
  const std::string bytes = voxel_bytes(v);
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

TEST(VolumeInputs, OffsetsBeyondAnyFileAreRefused) {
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

TEST(VolumeInputs, TruncatedDicomSliceIsRefused) {
  const std::string dir = scratch_dir("dicom") + "/series";
  Volume v({7, 6, 5}, {0.7, 1.3, 2.5}, {0, 0, 0}, Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  std::fill(v.data().begin(), v.data().end(), 100.0f);
  write_dicom_series(v, dir);
  std::filesystem::resize_file(dir + "/slice00002.dcm",
                               std::filesystem::file_size(dir + "/slice00002.dcm") - 30);
  expect_refused(dir, "slice00002.dcm': pixel data is truncated");
}

TEST(VolumeInputs, FifoInADicomDirectoryIsRefused) {
  // GDCM opens every file of the directory; a FIFO would block it.
  const std::string dir = scratch_dir("dicom") + "/series";
  Volume v({7, 6, 5}, {1, 1, 1}, {0, 0, 0}, Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  write_dicom_series(v, dir);
  ASSERT_EQ(::mkfifo((dir + "/pipe").c_str(), 0600), 0);
  expect_refused(dir, "'pipe', which is a FIFO");
}

TEST(VolumeInputs, MetaImageHeaderSizeIsChecked) {
  const std::string dir = scratch_dir("headersize");
  const Volume v = reference_volume();
  write_text(dir + "/v.raw", std::string(100, 'h') + voxel_bytes(v));
  auto mhd = [&](const std::string& name, const std::string& header_size) {
    write_text(dir + "/" + name,
               "ObjectType = Image\nNDims = 3\nDimSize = 7 6 5\nElementType = MET_FLOAT\n"
               "HeaderSize = " +
                   header_size + "\nElementDataFile = v.raw\n");
    return dir + "/" + name;
  };
  EXPECT_EQ(read_volume(mhd("skip.mhd", "100")).at(4, 3, 2), 234.0f);
  EXPECT_EQ(read_volume(mhd("end.mhd", "-1")).at(4, 3, 2), 234.0f);
  expect_refused(mhd("minus5.mhd", "-5"), "HeaderSize");
  expect_refused(mhd("huge.mhd", "1e30"), "HeaderSize");
  expect_refused(mhd("beyond.mhd", "200"), "truncated");
}
