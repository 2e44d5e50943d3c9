// DICOM series validation (issue 13): a valid series is damaged one tag of one slice at a
// time with GDCM itself, and each damage must be refused naming the directory and the slice.
// read_volume runs in a child process, so that a GDCM abort fails the test instead of ending
// the test binary.
#include <gdcmReader.h>
#include <gdcmWriter.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/volume/volume_io.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

std::string make_series(const std::string& name, int slices = 5) {
  const std::string dir = scratch_dir(name) + "/series";
  Volume v({7, 6, slices}, {0.7, 1.3, 2.5}, {-40.5, 12.25, 301.0},
           Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}});
  for (std::size_t i = 0; i < v.data().size(); ++i) v.data()[i] = static_cast<float>(i % 97);
  write_dicom_series(v, dir);
  return dir;
}

std::string slice(const std::string& dir, int k) {
  char name[32];
  std::snprintf(name, sizeof name, "/slice%05d.dcm", k);
  return dir + name;
}

void edit(const std::string& file, const std::function<void(gdcm::DataSet&)>& change) {
  gdcm::Reader r;
  r.SetFileName(file.c_str());
  ASSERT_TRUE(r.Read()) << file;
  change(r.GetFile().GetDataSet());
  gdcm::Writer w;
  w.SetFile(r.GetFile());
  w.SetFileName(file.c_str());
  ASSERT_TRUE(w.Write()) << file;
}

void set_string(const std::string& file, gdcm::Tag tag, gdcm::VR vr, std::string value) {
  if (value.size() % 2) value += ' ';
  edit(file, [&](gdcm::DataSet& ds) {
    gdcm::DataElement de(tag);
    de.SetVR(vr);
    de.SetByteValue(value.data(), static_cast<uint32_t>(value.size()));
    ds.Replace(de);
  });
}

void set_us(const std::string& file, gdcm::Tag tag, std::uint16_t value) {
  edit(file, [&](gdcm::DataSet& ds) {
    gdcm::DataElement de(tag);
    de.SetVR(gdcm::VR::US);
    de.SetByteValue(reinterpret_cast<const char*>(&value), 2);
    ds.Replace(de);
  });
}

void remove_tag(const std::string& file, gdcm::Tag tag) {
  edit(file, [&](gdcm::DataSet& ds) { ds.Remove(tag); });
}

struct ReadOutcome {
  int signal = 0;        // the signal that ended the child, 0 if none
  bool refused = false;  // InvalidInput or IoError (exit 2)
  std::string message;   // the error, or the spacing read
};

// read_volume(dir) in a child process.
ReadOutcome read_in_child(const std::string& dir) {
  int fd[2];
  if (::pipe(fd) != 0) return {-1, false, "pipe"};
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fd[0]);
    std::string msg;
    try {
      const Volume v = read_volume(dir);
      msg = "A" + std::to_string(v.spacing().x) + " " + std::to_string(v.spacing().y) + " " +
            std::to_string(v.spacing().z);
    } catch (const InvalidInput& e) {
      msg = std::string("R") + e.what();
    } catch (const IoError& e) {
      msg = std::string("R") + e.what();
    } catch (const std::exception& e) {
      msg = std::string("X") + e.what();
    }
    (void)!::write(fd[1], msg.data(), msg.size());
    ::_exit(0);
  }
  ::close(fd[1]);
  std::string text;
  char buf[512];
  ssize_t n;
  while ((n = ::read(fd[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
  ::close(fd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ReadOutcome r;
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.refused = !text.empty() && text[0] == 'R';
  r.message = text.empty() ? "" : text.substr(1);
  return r;
}

// The series in `dir` must be refused (exit 2), naming `dir`, the file `culprit` and holding
// `needle`.
void expect_refused(const std::string& dir, const std::string& culprit, const std::string& needle) {
  SCOPED_TRACE(culprit + ": " + needle);
  const ReadOutcome r = read_in_child(dir);
  EXPECT_EQ(r.signal, 0) << "read_volume was killed by a signal";
  EXPECT_TRUE(r.refused) << r.message;
  EXPECT_EQ(r.message.rfind(dir + ": ", 0), 0u) << r.message;
  EXPECT_NE(r.message.find(culprit + "'"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(needle), std::string::npos) << r.message;
}

const gdcm::Tag kIpp(0x0020, 0x0032), kIop(0x0020, 0x0037), kSpacing(0x0028, 0x0030),
    kRows(0x0028, 0x0010), kCols(0x0028, 0x0011), kBits(0x0028, 0x0100), kStored(0x0028, 0x0101),
    kModality(0x0008, 0x0060), kPixels(0x7fe0, 0x0010), kSamples(0x0028, 0x0002),
    kHigh(0x0028, 0x0102), kRep(0x0028, 0x0103);

// The position of slice k of make_series' volume, moved by (dx, 0, dz) mm.
std::string position(int k, double dx, double dz) {
  std::ostringstream s;
  s << -40.5 + dx << "\\12.25\\" << 301.0 + 2.5 * k + dz;
  return s.str();
}

}  // namespace

TEST(DicomSeries, ValidSeriesReadsWithItsSpacing) {
  const std::string dir = make_series("valid");
  write_text(dir + "/README.txt", "not DICOM: skipped, as GDCM does");
  std::filesystem::create_directories(dir + "/sub");
  const Volume v = read_volume(dir);
  EXPECT_EQ(v.size(), (std::array<int, 3>{7, 6, 5}));
  EXPECT_NEAR(v.spacing().x, 0.7, 1e-9);
  EXPECT_NEAR(v.spacing().y, 1.3, 1e-9);
  EXPECT_NEAR(v.spacing().z, 2.5, 1e-9);
  EXPECT_NEAR(v.origin().z, 301.0, 1e-9);
  EXPECT_EQ(v.value(v.offset(3, 2, 4)), static_cast<float>(v.offset(3, 2, 4) % 97));
}

TEST(DicomSeries, PositionsWithinTheToleranceAreAccepted) {
  // 0.005 mm off (a position written with two decimals): within 0.01 mm.
  const std::string dir = make_series("rounded");
  set_string(slice(dir, 2), kIpp, gdcm::VR::DS, position(2, 0.005, 0.005));
  EXPECT_NEAR(read_volume(dir).spacing().z, 2.5, 1e-9);
}

TEST(DicomSeries, AGapIsRefused) {
  const std::string dir = make_series("gap");
  for (int k : {3, 4}) set_string(slice(dir, k), kIpp, gdcm::VR::DS, position(k, 0, 10));
  expect_refused(dir, "slice00003.dcm", "lies 12.5 mm from 'slice00002.dcm'");
}

TEST(DicomSeries, SlicesAtOnePositionAreRefused) {
  const std::string dir = make_series("doubled");
  set_string(slice(dir, 3), kIpp, gdcm::VR::DS, position(2, 0, 0));
  expect_refused(dir, "slice00003.dcm", "at the position of 'slice00002.dcm'");
  const std::string all = make_series("one_position");
  for (int k = 0; k < 5; ++k) set_string(slice(all, k), kIpp, gdcm::VR::DS, position(0, 0, 0));
  expect_refused(all, "slice00001.dcm", "at the position of 'slice00000.dcm'");
}

TEST(DicomSeries, AShearedStackIsRefused) {
  // Gantry tilt: each slice 0.5 mm further along x.
  const std::string dir = make_series("sheared");
  for (int k = 1; k < 5; ++k)
    set_string(slice(dir, k), kIpp, gdcm::VR::DS, position(k, 0.5 * k, 0));
  expect_refused(dir, "slice00001.dcm", "sheared stack (gantry tilt?)");
}

TEST(DicomSeries, ABadPixelSpacingIsRefused) {
  const std::string dir = make_series("spacing0");
  set_string(slice(dir, 2), kSpacing, gdcm::VR::DS, "0\\0");  // GDCM would read 1 mm
  expect_refused(dir, "slice00002.dcm", "PixelSpacing must be positive");
  const std::string nan = make_series("spacing_nan");
  set_string(slice(nan, 1), kSpacing, gdcm::VR::DS, "nan\\1.3");
  expect_refused(nan, "slice00001.dcm", "PixelSpacing 'nan\\1.3' is not finite numbers");
  const std::string other = make_series("spacing_other");
  set_string(slice(other, 4), kSpacing, gdcm::VR::DS, "0.8\\1.3");
  expect_refused(other, "slice00004.dcm", "PixelSpacing 0.8 mm differs");
}

TEST(DicomSeries, SlicesThatDisagreeAreRefused) {
  const std::string rows = make_series("rows");  // GDCM puts it in a series of its own
  set_us(slice(rows, 2), kRows, 5);
  expect_refused(rows, "slice00002.dcm", "size (columns x rows) 7 x 5 differs from 7 x 6");
  const std::string bits = make_series("bits");
  set_us(slice(bits, 2), kBits, 8);
  set_us(slice(bits, 2), kStored, 8);
  set_us(slice(bits, 2), kHigh, 7);
  expect_refused(bits, "slice00002.dcm", "pixel format 8 of 8 bits");
  const std::string modality = make_series("modality");
  set_string(slice(modality, 1), kModality, gdcm::VR::CS, "MR");
  expect_refused(modality, "slice00001.dcm", "Modality 'MR' differs from 'CT'");
  const std::string turned = make_series("orientation");
  set_string(slice(turned, 3), kIop, gdcm::VR::DS, "0\\1\\0\\-1\\0\\0");
  expect_refused(turned, "slice00003.dcm", "ImageOrientationPatient differs");
}

TEST(DicomSeries, IncompleteSlicesAreRefused) {
  const std::string pixels = make_series("no_pixels");  // GDCM would leave it out
  remove_tag(slice(pixels, 2), kPixels);
  expect_refused(pixels, "slice00002.dcm", "an image without pixel data");
  const std::string ipp = make_series("no_position");  // GDCM would put it at 0,0,0
  remove_tag(slice(ipp, 1), kIpp);
  expect_refused(ipp, "slice00001.dcm", "has no ImagePositionPatient");
  const std::string nan = make_series("nan_position");
  set_string(slice(nan, 1), kIpp, gdcm::VR::DS, "nan\\12.25\\303.5");
  expect_refused(nan, "slice00001.dcm", "ImagePositionPatient 'nan\\12.25\\303.5' is not finite");
  const std::string iop = make_series("bad_orientation");
  set_string(slice(iop, 0), kIop, gdcm::VR::DS, "1\\0\\0\\1\\0\\0");
  expect_refused(iop, "slice00000.dcm", "not two orthogonal unit vectors");
}

TEST(DicomSeries, ASingleSliceIsRefused) {
  expect_refused(make_series("single", 1), "slice00000.dcm", "the only slice of its series");
}

TEST(DicomSeries, WhatGdcmAbortsOnIsRefused) {
  // Each of these ends the process in GDCM 3.0.21 (Debian keeps its assertions): RAWCodec's
  // length assertion, PixelFormat's sample-count assertion, the palette assertion of
  // PixmapReader, and the file meta reader's assertion on a file cut inside its header.
  const std::string bits = make_series("bits12");
  set_us(slice(bits, 1), kBits, 12);
  expect_refused(bits, "slice00001.dcm", "BitsAllocated is 12");
  const std::string samples = make_series("samples0");
  set_us(slice(samples, 1), kSamples, 0);
  expect_refused(samples, "slice00001.dcm", "SamplesPerPixel is 0");
  const std::string palette = make_series("palette");
  set_string(slice(palette, 1), gdcm::Tag(0x0028, 0x0004), gdcm::VR::CS, "PALETTE COLOR");
  expect_refused(palette, "slice00001.dcm", "PhotometricInterpretation is 'PALETTE COLOR'");
  const std::string cut = make_series("cut_header");
  std::filesystem::resize_file(slice(cut, 2), 300);
  expect_refused(cut, "slice00002.dcm", "GDCM aborts reading it");
}

TEST(DicomSeries, LengthsBeyondTheFileAreRefusedWithoutTheirMemory) {
  // A sparse 4 GB tail after the pixel data: GDCM parsed it as elements for minutes.
  const std::string tail = make_series("sparse_tail");
  std::filesystem::resize_file(slice(tail, 2), std::uintmax_t{4} << 30);
  expect_refused(tail, "slice00002.dcm", "bytes follow the 84 bytes of pixel data");
  // A pixel data length of almost 4 GB in an 84-byte element: GDCM allocated it (4 GB, a
  // minute). The declared length is checked against the file before GDCM reads the value.
  const std::string length = make_series("pixel_length");
  std::string bytes = read_text(slice(length, 2));
  const auto at = bytes.rfind(std::string("\xe0\x7f\x10\x00", 4));
  ASSERT_NE(at, std::string::npos);
  const bool explicit_vr =
      bytes.compare(at + 4, 2, "OW") == 0 || bytes.compare(at + 4, 2, "OB") == 0;
  const std::uint32_t huge = 0xfffffff0;
  std::memcpy(&bytes[at + (explicit_vr ? 8 : 4)], &huge, 4);
  write_text(slice(length, 2), bytes);
  expect_refused(length, "slice00002.dcm",
                 "pixel data is truncated: its element claims 4294967280 bytes, the file holds "
                 "84 after it");
}

TEST(DicomSeries, EveryTruncationIsRefused) {
  // A slice cut at any length: refused, never read, never a crash (a file named .dcm must be
  // DICOM, also when too short to show the DICM mark).
  const std::string dir = make_series("truncated", 3);
  const std::string whole = read_text(slice(dir, 1));
  for (std::size_t n = 0; n < whole.size(); n += 24) {
    write_text(slice(dir, 1), whole.substr(0, n));
    SCOPED_TRACE(n);
    const ReadOutcome r = read_in_child(dir);
    EXPECT_EQ(r.signal, 0);
    EXPECT_TRUE(r.refused) << r.message;
  }
}

TEST(DicomSeries, ADanglingLinkIsRefused) {
  // GDCM's listing of the directory would stop at it.
  const std::string dir = make_series("dangling");
  std::filesystem::create_symlink(dir + "/gone.dcm", dir + "/slice00005.dcm");
  expect_refused(dir, "slice00005.dcm", "a symbolic link to nothing");
}

TEST(DicomSeries, TheToolExitsWith2AndOneLineNamingTheDirectory) {
  const std::string dir = make_series("cli");
  for (int k : {3, 4}) set_string(slice(dir, k), kIpp, gdcm::VR::DS, position(k, 0, 10));
  const std::string mesh = scratch_dir("cli_mesh") + "/tetra.off";
  write_text(mesh,
             "OFF\n4 4 0\n-38 14 304\n-36 14 304\n-38 17 304\n-38 14 308\n"
             "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const auto r = run_command("timeout 20 " + std::string(refine_mesh_path()) + " " + dir + " " +
                             mesh + " -q -o " + mesh + ".out.off");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_NE(r.output.find(dir + ": DICOM file '"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("slice00003.dcm"), std::string::npos) << r.output;
  EXPECT_FALSE(file_exists(mesh + ".out.off"));
}
