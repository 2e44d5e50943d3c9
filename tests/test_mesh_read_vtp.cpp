// VTK XML PolyData in: what VTK's own writer makes in each of its encodings, refine-mesh's
// own .vtp output, and malformed files, each refused with the file and the problem named.
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <sstream>

#include "refine/core/errors.h"
#include "refine/mesh/mesh_io.h"
#include "refine/phantom/phantom.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

TriangleSoup sample_mesh() {
  Ellipsoid e;
  e.centre = {-12.345678901234, 5.5, 100.25};
  e.semi_axes = {7, 5, 3};
  InitialMeshSpec s;
  s.subdivisions = 2;
  s.max_deviation_mm = 0.3;
  s.tangential_jitter = 0.2;
  return initial_mesh(e, s).to_soup();
}

// A triangle with its smallest corner first, orientation kept.
std::array<int, 3> canonical(const Triangle& t) {
  const int k = static_cast<int>(std::min_element(t.begin(), t.end()) - t.begin());
  return {t[k], t[(k + 1) % 3], t[(k + 2) % 3]};
}

std::vector<std::array<int, 3>> sorted_triangles(const TriangleSoup& m) {
  std::vector<std::array<int, 3>> out;
  for (const Triangle& t : m.triangles) out.push_back(canonical(t));
  std::sort(out.begin(), out.end());
  return out;
}

std::string refusal(const std::string& path) {
  return refine::testing::refusal_naming<InvalidInput>(path, [&] { read_mesh(path); });
}

std::string refusal_of(const std::string& name, const std::string& content) {
  const std::string path = scratch_dir("vtp_bad") + "/" + name;
  write_text(path, content);
  return refusal(path);
}

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  std::memcpy(s.data(), &v, 4);
  return s;
}

// A VTK XML file of one piece of a single triangle whose arrays are `points` and the
// connectivity and offsets given (their DataArray elements, whole), after `file_attributes`.
std::string one_piece(const std::string& file_attributes, const std::string& points,
                      const std::string& connectivity, const std::string& offsets,
                      const std::string& appended = "") {
  return "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" " + file_attributes +
         ">\n<PolyData>\n<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\">\n" + "<Points>\n" +
         points + "\n</Points>\n<Polys>\n" + connectivity + "\n" + offsets +
         "\n</Polys>\n</Piece>\n</PolyData>\n" +
         (appended.empty()
              ? ""
              : "<AppendedData encoding=\"raw\">\n_" + appended + "\n</AppendedData>\n") +
         "</VTKFile>\n";
}

const std::string kAsciiPoints =
    "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0 1 0 0 0 1 "
    "0</DataArray>";
const std::string kAsciiConnectivity =
    "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">0 1 2</DataArray>";
const std::string kAsciiOffsets =
    "<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">3</DataArray>";

}  // namespace

TEST(MeshReadVtp, EveryEncodingVtksWriterHasReadsTheSameMesh) {
  if (run_command("/usr/bin/python3 -c 'import vtk'").exit_code != 0)
    GTEST_SKIP() << "python3-vtk9 is not installed (the test command of .ci/build.sh installs it)";
  const std::string dir = scratch_dir("vtp");
  const TriangleSoup m = sample_mesh();
  write_mesh(m, dir + "/m.vtk");
  const CommandResult made = run_command("/usr/bin/python3 " + std::string(TESTS_DIR) +
                                         "/vtk_write_vtp_variants.py " + dir + "/m.vtk " + dir);
  ASSERT_EQ(made.exit_code, 0) << made.output;
  std::istringstream files(made.output);
  int read = 0;
  for (std::string path; std::getline(files, path);) {
    if (path.empty()) continue;
    SCOPED_TRACE(path);
    std::optional<CoordinateSpace> space;
    const TriangleSoup r = read_mesh(path, &space);
    ASSERT_EQ(r.positions.size(), m.positions.size());
    double worst = 0;
    for (std::size_t i = 0; i < m.positions.size(); ++i)
      worst = std::max(worst, norm(r.positions[i] - m.positions[i]));
    EXPECT_LT(worst, 1e-9);  // Float64 points; VTK's ASCII keeps about 17 digits
    EXPECT_EQ(sorted_triangles(r), sorted_triangles(m));
    const bool slicer = path.find("slicer_ras") != std::string::npos;
    EXPECT_EQ(space.has_value(), slicer);
    if (slicer && space) {
      EXPECT_EQ(*space, CoordinateSpace::RAS);
    }
    ++read;
  }
  EXPECT_EQ(read, 15);  // ascii, 12 binary and appended, strips, Slicer's
}

TEST(MeshReadVtp, RefineMeshsOwnVtpReadsBackBitForBit) {
  TriangleSoup m = sample_mesh();
  m.positions[0] = {0.1 + 0.2, -1.0 / 3.0, 123456789.123456789};
  m.positions[1] = {1e-300, -4.9e-324, 6.02214076e23};
  const std::string path = scratch_dir("vtp") + "/own.vtp";
  MeshWriteOptions o;
  o.space = CoordinateSpace::RAS;
  write_mesh(m, path, o);
  std::optional<CoordinateSpace> space;
  const TriangleSoup r = read_mesh(path, &space);
  ASSERT_EQ(r.positions.size(), m.positions.size());
  // Written in RAS: x and y come back negated, as the tag says to read them.
  for (std::size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3 lps{-r.positions[i].x, -r.positions[i].y, r.positions[i].z};
    EXPECT_EQ(std::memcmp(&lps, &m.positions[i], sizeof lps), 0) << "vertex " << i;
  }
  EXPECT_EQ(r.triangles, m.triangles);
  ASSERT_TRUE(space.has_value());
  EXPECT_EQ(*space, CoordinateSpace::RAS);
}

TEST(MeshReadVtp, OneTriangleInAsciiAndRawAppendedData) {
  const std::string dir = scratch_dir("vtp");
  write_text(dir + "/ascii.vtp", one_piece("", kAsciiPoints, kAsciiConnectivity, kAsciiOffsets));
  const TriangleSoup a = read_mesh(dir + "/ascii.vtp");
  ASSERT_EQ(a.triangles.size(), 1u);
  EXPECT_EQ(a.positions[1], (Vec3{1, 0, 0}));
  // Raw appended, UInt32 headers: each array is its byte count, then its bytes.
  std::string data;
  for (const float x : {0.f, 0.f, 0.f, 2.f, 0.f, 0.f, 0.f, 2.f, 0.f})
    data += std::string(reinterpret_cast<const char*>(&x), 4);
  const std::string points = le32(36) + data;
  const std::string connectivity = le32(12) + le32(0) + le32(1) + le32(2);
  const std::string offsets = le32(4) + le32(3);
  write_text(dir + "/raw.vtp",
             one_piece("byte_order=\"LittleEndian\" header_type=\"UInt32\"",
                       "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" "
                       "offset=\"0\"/>",
                       "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" "
                       "offset=\"40\"/>",
                       "<DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" "
                       "offset=\"56\"/>",
                       points + connectivity + offsets));
  const TriangleSoup r = read_mesh(dir + "/raw.vtp");
  ASSERT_EQ(r.triangles.size(), 1u);
  EXPECT_EQ(r.positions[2], (Vec3{0, 2, 0}));
}

TEST(MeshReadVtp, MalformedFilesAreRefusedNamingTheProblem) {
  const std::string raw_file = "byte_order=\"LittleEndian\" header_type=\"UInt32\"";
  const std::string appended_points =
      "<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"/>";
  // Not PolyData, and not VTK XML at all.
  EXPECT_NE(refusal_of("grid.vtp", "<VTKFile type=\"UnstructuredGrid\"></VTKFile>")
                .find("not "
                      "PolyData"),
            std::string::npos);
  EXPECT_NE(refusal_of("text.vtp", "hello").find("not a VTK XML file"), std::string::npos);
  // A compressor this reader does not inflate is named.
  EXPECT_NE(refusal_of("lz4.vtp", one_piece("compressor=\"vtkLZ4DataCompressor\"", kAsciiPoints,
                                            kAsciiConnectivity, kAsciiOffsets))
                .find("vtkLZ4DataCompressor"),
            std::string::npos);
  // Too few ASCII values for the counts, an index out of range, offsets that fall.
  EXPECT_NE(refusal_of("few.vtp", one_piece("",
                                            "<DataArray type=\"Float64\" NumberOfComponents=\"3\" "
                                            "format=\"ascii\">0 0 0 1 0 0</DataArray>",
                                            kAsciiConnectivity, kAsciiOffsets))
                .find("6 values where its counts give 9"),
            std::string::npos);
  EXPECT_NE(refusal_of("index.vtp", one_piece("", kAsciiPoints,
                                              "<DataArray type=\"Int64\" Name=\"connectivity\" "
                                              "format=\"ascii\">0 1 7</DataArray>",
                                              kAsciiOffsets))
                .find("out of range"),
            std::string::npos);
  // Appended data cut short, and a header claiming more than the file holds.
  EXPECT_NE(refusal_of("short.vtp", one_piece(raw_file, appended_points, kAsciiConnectivity,
                                              kAsciiOffsets, le32(36) + "abc"))
                .find("truncated"),
            std::string::npos);
  EXPECT_NE(refusal_of("claims.vtp", one_piece(raw_file, appended_points, kAsciiConnectivity,
                                               kAsciiOffsets, le32(4000000000u) + "abc"))
                .find("claims 4000000000 bytes, its counts give 36"),
            std::string::npos);
  // A zlib block that does not inflate, and one claiming far more than zlib can make of it.
  const std::string zlib_file = raw_file + " compressor=\"vtkZLibDataCompressor\"";
  EXPECT_NE(refusal_of("corrupt.vtp",
                       one_piece(zlib_file, appended_points, kAsciiConnectivity, kAsciiOffsets,
                                 le32(1) + le32(36) + le32(0) + le32(5) + "junk!"))
                .find("does not inflate"),
            std::string::npos);
  // 5,000 points in 2 blocks of one byte each.
  std::string sizes = le32(1) + le32(1);
  const std::string bomb =
      "<VTKFile type=\"PolyData\" " + zlib_file +
      "><PolyData><Piece NumberOfPoints=\"5000\" NumberOfPolys=\"0\"><Points>" + appended_points +
      "</Points></Piece></PolyData><AppendedData encoding=\"raw\">_" + le32(2) + le32(32768) +
      le32(60000 - 32768) + sizes + std::string(2, 'x') + "</AppendedData></VTKFile>";
  EXPECT_NE(refusal_of("bomb.vtp", bomb).find("more than zlib can inflate"), std::string::npos);
  // UInt64 block sizes whose sum wraps around to a few bytes.
  auto le64 = [](std::uint64_t v) { return std::string(reinterpret_cast<const char*>(&v), 8); };
  const std::string wrap =
      "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" header_type=\"UInt64\" "
      "compressor=\"vtkZLibDataCompressor\"><PolyData><Piece NumberOfPoints=\"3\" "
      "NumberOfPolys=\"0\"><Points>" +
      appended_points + "</Points></Piece></PolyData><AppendedData encoding=\"raw\">_" + le64(2) +
      le64(24) + le64(12) + le64(std::uint64_t{1} << 62) + le64(-(std::uint64_t{1} << 62) + 8) +
      "12345678</AppendedData></VTKFile>";
  EXPECT_NE(refusal_of("wrap.vtp", wrap).find("more bytes than the file holds"), std::string::npos);
  // Offsets no file can hold (and an infinite one), values out of their type's range.
  for (const char* offset : {"1e30", "inf"})
    EXPECT_NE(refusal_of("offset.vtp",
                         one_piece("", kAsciiPoints, kAsciiConnectivity,
                                   std::string("<DataArray type=\"Float64\" Name=\"offsets\" "
                                               "format=\"ascii\">") +
                                       offset + "</DataArray>"))
                  .find("cells of 3 corners or more the file can hold"),
              std::string::npos)
        << offset;
  EXPECT_NE(refusal_of("uint8.vtp", one_piece("", kAsciiPoints,
                                              "<DataArray type=\"UInt8\" Name=\"connectivity\" "
                                              "format=\"ascii\">0 1 300</DataArray>",
                                              kAsciiOffsets))
                .find("300 is not a value of type UInt8"),
            std::string::npos);
  // A file cut short (no appended data: all XML), and a piece whose count is left out.
  const std::string whole = one_piece("", kAsciiPoints, kAsciiConnectivity, kAsciiOffsets);
  EXPECT_NE(refusal_of("cut.vtp", whole.substr(0, whole.find("</Piece>")))
                .find("is never closed (truncated?)"),
            std::string::npos);
  std::string no_count = whole;
  no_count.erase(no_count.find(" NumberOfPolys=\"1\""), 18);
  EXPECT_NE(refusal_of("nocount.vtp", no_count).find("has arrays but no NumberOfPolys"),
            std::string::npos);
  // Empty cells (a file of many zero offsets), and a Piece outside its PolyData.
  EXPECT_NE(refusal_of("empty_cells.vtp", one_piece("", kAsciiPoints, kAsciiConnectivity,
                                                    "<DataArray type=\"Int64\" Name=\"offsets\" "
                                                    "format=\"ascii\">0</DataArray>"))
                .find("cells of 3 corners or more"),
            std::string::npos);
  std::string outside = whole;
  outside.insert(outside.find("</VTKFile>"),
                 "<Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Polys>" + kAsciiConnectivity +
                     kAsciiOffsets + "</Polys></Piece>");
  const std::string outside_path = scratch_dir("vtp") + "/outside.vtp";
  write_text(outside_path, outside);
  EXPECT_EQ(read_mesh(outside_path).triangles.size(), 1u);  // the PolyData's own triangle only
  // Deep nesting is refused at once (its arrays were placed by a walk up the stack).
  std::string deep = "<VTKFile type=\"PolyData\"><PolyData>";
  for (int k = 0; k < 200000; ++k) deep += "<a>";
  for (int k = 0; k < 100000; ++k) deep += "<DataArray/>";
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(refusal_of("deep.vtp", deep).find("never closed"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // Base64 with a character outside its alphabet.
  EXPECT_NE(
      refusal_of("base64.vtp", one_piece(raw_file,
                                         "<DataArray type=\"Float32\" NumberOfComponents=\"3\" "
                                         "format=\"binary\">JAAAAA*A</DataArray>",
                                         kAsciiConnectivity, kAsciiOffsets))
          .find("base64"),
      std::string::npos);
  // A NUL byte in the XML before any appended data.
  EXPECT_NE(
      refusal_of("nul.vtp", std::string("<VTKFile type=\"PolyData\">\0", 26)).find("NUL byte"),
      std::string::npos);
}

namespace {

// A triangle's points (0, 0, 0), (e, 0, 0), (0, e, 0) as Float32 in two zlib blocks, the first
// `first_block` bytes long (VTK splits arrays into blocks of its block size), with UInt32
// headers in the file's byte order; `last_as_zero`: the last block's size written as 0 (VTK's
// "as large as the others"). Read back by read_mesh.
TriangleSoup two_block_triangle(float e, std::size_t first_block, bool big_endian,
                                bool last_as_zero) {
  auto in_order = [big_endian](const void* p, int n) {
    std::string s(static_cast<const char*>(p), static_cast<std::size_t>(n));
    if (big_endian) std::reverse(s.begin(), s.end());
    return s;
  };
  auto word = [&](std::size_t v) {
    const auto w = static_cast<std::uint32_t>(v);
    return in_order(&w, 4);
  };
  std::string data;
  for (const float x : {0.f, 0.f, 0.f, e, 0.f, 0.f, 0.f, e, 0.f}) data += in_order(&x, 4);
  auto pack = [](const std::string& raw) {
    uLongf n = compressBound(static_cast<uLong>(raw.size()));
    std::string out(n, '\0');
    compress(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(raw.data()),
             static_cast<uLong>(raw.size()));
    out.resize(n);
    return out;
  };
  const std::string a = pack(data.substr(0, first_block)), b = pack(data.substr(first_block));
  const std::size_t last = data.size() - first_block;
  const std::string payload = word(2) + word(first_block) + word(last_as_zero ? 0 : last) +
                              word(a.size()) + word(b.size()) + a + b;
  const std::string path = scratch_dir("vtp") + "/zlib.vtp";
  write_text(path,
             one_piece(std::string("byte_order=\"") + (big_endian ? "BigEndian" : "LittleEndian") +
                           "\" header_type=\"UInt32\" compressor=\"vtkZLibDataCompressor\"",
                       "<DataArray type=\"Float32\" NumberOfComponents=\"3\" "
                       "format=\"appended\" offset=\"0\"/>",
                       kAsciiConnectivity, kAsciiOffsets, payload));
  return read_mesh(path);
}

}  // namespace

TEST(MeshReadVtp, ZlibBlocksInflateInEitherByteOrder) {
  for (const bool big_endian : {false, true}) {
    SCOPED_TRACE(big_endian ? "big-endian" : "little-endian");
    // Blocks of 24 and 12 bytes, then two of 18 with the last one's size given as 0.
    for (const auto& [first, last_as_zero] : {std::pair{24, false}, std::pair{18, true}}) {
      const float e = static_cast<float>(first) / 6;
      const TriangleSoup r = two_block_triangle(e, first, big_endian, last_as_zero);
      ASSERT_EQ(r.positions.size(), 3u);
      EXPECT_EQ(r.positions[1], (Vec3{e, 0, 0}));
      EXPECT_EQ(r.positions[2], (Vec3{0, e, 0}));
    }
  }
}
