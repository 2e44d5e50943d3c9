// End-to-end runs on hostile inputs (issue 13): each must end at once with exit 2, one line
// on stderr naming the file, and no output written. Beside them, every output format fed back
// in as the mesh (issue 11).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "refine/mesh/mesh_io.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine::testing;

namespace {

class HostileInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch_dir("hostile");
    phantom_ = run_make_phantom("-o " + dir_ + "/sphere.nrrd --mesh " + dir_ + "/init.off");
    refine::Volume v({6, 5, 4}, {1, 1, 1}, {0, 0, 0},
                     refine::Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
    refine::write_volume(v, dir_ + "/small.nii");
  }
  void SetUp() override { ASSERT_EQ(phantom_.exit_code, 0) << phantom_.output; }
  static std::string path(const std::string& name) { return dir_ + "/" + name; }
  static std::string write(const std::string& name, const std::string& content) {
    write_text(path(name), content);
    return path(name);
  }

  // Runs refine-mesh on (volume, mesh) under a timeout: exit 2, one line naming `culprit`
  // (and holding `needle`), no output file.
  void expect_refused(const std::string& volume, const std::string& mesh,
                      const std::string& culprit, const std::string& needle) {
    SCOPED_TRACE(culprit);
    const std::string out = path("out.off");
    const auto r = run_command("timeout 20 " + std::string(refine_mesh_path()) + " " + volume +
                               " " + mesh + " -q -o " + out);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_NE(r.output.find(culprit), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
    EXPECT_FALSE(file_exists(out));
  }
  void expect_volume_refused(const std::string& volume, const std::string& needle) {
    expect_refused(volume, path("init.off"), volume, needle);
  }

  static std::string dir_;
  static CommandResult phantom_;
};
std::string HostileInputs::dir_;
CommandResult HostileInputs::phantom_;

const std::string kAsciiHead =
    "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n";

}  // namespace

TEST_F(HostileInputs, AsciiNrrdThatCrashedItk) {
  // Stack smashing (exit 134) and segfaults (139) in ITK 5.2's ASCII parser.
  write("nul.raw", std::string(100000, '\0'));
  expect_volume_refused(write("nul.nhdr", kAsciiHead + "data file: nul.raw\n"), "element 0");
  expect_volume_refused(write("blank.nrrd", kAsciiHead + "\n" + std::string(64, ' ')), "truncated");
  std::filesystem::create_symlink("/dev/zero", path("zero.txt"));
  expect_volume_refused(write("device.nhdr", kAsciiHead + "data file: zero.txt\n"),
                        "character device");
}

TEST_F(HostileInputs, DataFilesOutsideTheHeadersDirectory) {
  expect_volume_refused(write("passwd.nhdr",
                              "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                              "data file: /etc/passwd\n"),
                        "outside the header's directory");
  expect_volume_refused(write("passwd.mhd",
                              "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\n"
                              "ElementType = MET_UCHAR\nElementDataFile = ../../etc/passwd\n"),
                        "outside the header's directory");
}

TEST_F(HostileInputs, BrokenCompressedStreams) {
  std::string voxels(8 * 4, '\0');
  const std::string z = gzip(voxels);
  expect_volume_refused(write("cut.nrrd",
                              "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\n"
                              "encoding: gzip\nendian: little\n\n" +
                                  z.substr(0, z.size() - 4)),
                        "truncated");
  // 1 MB of gzip expanding to 1 GB behind a 120-voxel header.
  const std::string nii = read_text(path("small.nii"));
  const std::string bomb = gzip(nii, std::size_t{1} << 30);
  expect_volume_refused(write("bomb.nii.gz", bomb), "expands beyond");
  const std::string mha_head =
      "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_FLOAT\n"
      "CompressedData = True\nCompressedDataSize = ";
  expect_volume_refused(write("large.mha", mha_head + std::to_string(2 * z.size()) +
                                               "\nElementDataFile = LOCAL\n" + z),
                        "data not read completely");
}

TEST_F(HostileInputs, NonFiniteNifti) {
  std::string nii = read_text(path("small.nii"));
  const float nan = std::nanf("");
  std::memcpy(nii.data() + 112, &nan, 4);
  expect_volume_refused(write("slope.nii", nii), "scl_slope");
  nii = read_text(path("small.nii"));
  const float inf = INFINITY;
  std::memcpy(nii.data() + 352 + 4 * 7, &inf, 4);
  expect_volume_refused(write("inf.nii", nii), "voxel (1, 1, 0) is inf");
}

TEST_F(HostileInputs, FifosAndDevicesFailAtOnce) {
  ASSERT_EQ(::mkfifo(path("fifo.nrrd").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(path("fifo.ply").c_str(), 0600), 0);
  expect_volume_refused(path("fifo.nrrd"), "is a FIFO");
  expect_refused(path("sphere.nrrd"), path("fifo.ply"), path("fifo.ply"), "is a FIFO");
  std::filesystem::create_symlink("/dev/zero", path("zero.off"));
  expect_refused(path("sphere.nrrd"), path("zero.off"), path("zero.off"), "character device");
}

TEST_F(HostileInputs, LegacyVtkCellSizeMinusOne) {
  const std::string vtk = write("minus1.vtk",
                                "# vtk DataFile Version 4.2\nm\nASCII\nDATASET POLYDATA\n"
                                "POINTS 4 float\n40 50 50 60 50 50 50 60 50 50 50 60\n"
                                "POLYGONS 2 8\n-1 0 2 1\n3 0 1 3\n");
  expect_refused(path("sphere.nrrd"), vtk, vtk, "size -1");
}

TEST_F(HostileInputs, FuzzFindingsStayFixed) {
  // Inputs on which a fuzz target (tests/fuzz) once failed: refused cleanly now.
  const std::filesystem::path root = std::filesystem::path(TESTS_DIR) / "fuzz" / "regressions";
  int cases = 0;
  for (const auto& kind : std::filesystem::directory_iterator(root)) {
    const std::string k = kind.path().filename().string();
    const bool volume = k == "nrrd" || k == "nifti" || k == "metaimage";
    for (const auto& input : std::filesystem::directory_iterator(kind.path())) {
      const std::string p = input.path().string();
      if (volume)
        expect_volume_refused(p, "");
      else
        expect_refused(path("sphere.nrrd"), p, p, "");
      ++cases;
    }
  }
  EXPECT_GT(cases, 0);
}

TEST_F(HostileInputs, VtpWhoseCompressedBlockIsCorrupt) {
  // As vtkXMLPolyDataWriter's default (appended raw, zlib) lays it out, with a block of junk.
  auto le32 = [](std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  const std::string vtp =
      write("corrupt.vtp",
            "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" header_type=\"UInt32\" "
            "compressor=\"vtkZLibDataCompressor\"><PolyData><Piece NumberOfPoints=\"3\" "
            "NumberOfPolys=\"1\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" "
            "format=\"appended\" offset=\"0\"/></Points><Polys><DataArray type=\"Int32\" "
            "Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray><DataArray type=\"Int32\" "
            "Name=\"offsets\" format=\"ascii\">3</DataArray></Polys></Piece></PolyData>"
            "<AppendedData encoding=\"raw\">_" +
                le32(1) + le32(36) + le32(0) + le32(5) + "junk!</AppendedData></VTKFile>");
  expect_refused(path("sphere.nrrd"), vtp, vtp, "does not inflate");
}

// Issue 11: every output of the tool reads back in as its MESH, each format's SPACE tag
// read (an output in RAS is the same mesh as one in LPS once read).
TEST_F(HostileInputs, EveryOutputFormatReadsBackInAsTheMesh) {
  for (const std::string ext : {".vtk", ".vtp", ".ply", ".stl", ".obj", ".off"}) {
    SCOPED_TRACE(ext);
    std::string again[2];
    for (int k = 0; k < 2; ++k) {
      const std::string space = k ? "ras" : "lps";
      const std::string out = path("out_" + space + ext);
      const auto first = run_refine_mesh(path("sphere.nrrd") + " " + path("init.off") +
                                         " --steps ED -q --output-space " + space + " -o " + out);
      ASSERT_EQ(first.exit_code, 0) << first.output;
      again[k] = path("again_" + space + ext + ".off");
      const auto second =
          run_refine_mesh(path("sphere.nrrd") + " " + out + " --steps ED -q -o " + again[k]);
      ASSERT_EQ(second.exit_code, 0) << second.output;
    }
    const refine::TriangleSoup a = refine::read_mesh(again[0]), b = refine::read_mesh(again[1]);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    double worst = 0;
    for (std::size_t i = 0; i < a.positions.size(); ++i)
      worst = std::max(worst, refine::norm(a.positions[i] - b.positions[i]));
    EXPECT_LT(worst, 1e-3);  // STL stores floats
  }
}
