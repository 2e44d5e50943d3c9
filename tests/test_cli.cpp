// End-to-end runs of the executables, including the runs that must fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "refine/mesh/mesh_io.h"
#include "refine/mesh/topology.h"
#include "test_support.h"

using namespace refine::testing;
using refine::MeshWriteOptions;
using refine::read_mesh;
using refine::TriangleSoup;

namespace {

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch_dir("cli");
    phantom_ = run_make_phantom("-o " + dir_ + "/sphere.nrrd --mesh " + dir_ + "/init.off");
  }
  void SetUp() override {
    // A failed fixture must fail every test, not skip it.
    ASSERT_EQ(phantom_.exit_code, 0) << phantom_.output;
  }
  static CommandResult phantom_;
  static std::string dir_;
  std::string vol() const { return dir_ + "/sphere.nrrd"; }
  std::string mesh() const { return dir_ + "/init.off"; }

  // A mesh file with this content must be refused with exit 2 and a message holding needle.
  void expect_mesh_rejected(const std::string& name, const std::string& content,
                            const std::string& needle, const std::string& out) {
    write_text(dir_ + "/" + name, content);
    expect_failure(vol() + " " + dir_ + "/" + name, 2, needle, out);
  }

  // A failing run: exit code, one message naming the culprit, and no output file.
  void expect_failure(const std::string& args, int code, const std::string& needle,
                      const std::string& out) {
    const auto r = run_refine_mesh(args + " -o " + out);
    EXPECT_EQ(r.exit_code, code) << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
    EXPECT_FALSE(file_exists(out)) << out;
    for (const auto& entry : std::filesystem::directory_iterator(dir_))
      EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos)
          << "temporary file left: " << entry.path();
  }
};
std::string Cli::dir_;
CommandResult Cli::phantom_;

}  // namespace

TEST_F(Cli, HelpAndVersion) {
  const auto h = run_refine_mesh("--help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.output.find("--max-distance"), std::string::npos);
  EXPECT_NE(h.output.find("Exit codes"), std::string::npos);
  const auto v = run_refine_mesh("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.output.find("refine-mesh"), std::string::npos);
}

TEST_F(Cli, FullProtocolPrintsTableAndReport) {
  const std::string out = dir_ + "/out.ply", report = dir_ + "/report.json";
  const auto r =
      run_refine_mesh(vol() + " " + mesh() + " --quality 0.8 -o " + out + " --report " + report);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("inacc (mm)"), std::string::npos);
  EXPECT_NE(r.output.find("S_C"), std::string::npos);
  ASSERT_TRUE(file_exists(out));
  const nlohmann::json json = nlohmann::json::parse(read_text(report));
  EXPECT_EQ(json["quality_after"]["q_area_histogram"].size(), 10u);
  EXPECT_EQ(json["parameters"]["max_distance_mm"], 3);  // 3 voxel lengths of the phantom
  EXPECT_EQ(json["target_reached"], true);
  const auto q = run_refine_mesh(vol() + " " + mesh() + " -q -o " + dir_ + "/quiet.off");
  EXPECT_EQ(q.exit_code, 0);
  EXPECT_TRUE(q.output.empty()) << q.output;
}

TEST_F(Cli, SameOutputForOneAndTwoThreads) {
  // The paper's protocol, remeshing with adaptive sizing and both targets, and a start from
  // a threshold: byte-identical outputs (with their per-vertex arrays) for 1 and 2 threads.
  for (const std::string& run :
       {vol() + " " + mesh(), vol() + " " + mesh() + " --max-deviation 0.05 --min-angle 30",
        vol() + " --init-threshold 50"}) {
    SCOPED_TRACE(run);
    const std::string a = dir_ + "/t1.vtk", b = dir_ + "/t2.vtk";
    ASSERT_EQ(run_refine_mesh(run + " -q --threads 1 -o " + a).exit_code, 0);
    ASSERT_EQ(run_refine_mesh(run + " -q --threads 2 -o " + b).exit_code, 0);
    EXPECT_EQ(read_text(a), read_text(b));
  }
}

TEST_F(Cli, UnreachableQualityExitsThreeWithBestMesh) {
  const std::string out = dir_ + "/best.off";
  const auto r = run_refine_mesh(vol() + " " + mesh() + " --quality 0.99 --max-cycles 3 -o " + out);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_TRUE(file_exists(out));
  EXPECT_NE(r.output.find("not reached"), std::string::npos);
}

TEST_F(Cli, BadInputsFailCleanly) {
  const std::string out = dir_ + "/never.off";
  expect_failure(dir_ + "/missing.nrrd " + mesh(), 2, "missing.nrrd", out);
  expect_failure(vol() + " " + dir_ + "/missing.off", 2, "missing.off", out);
  expect_mesh_rejected("mesh.xyz", "1 2 3\n", "unsupported mesh format", out);
  // --strict refuses what the repair stage would mend.
  write_text(dir_ + "/nonmanifold.off",
             "OFF\n5 6 0\n40 50 50\n60 50 50\n50 60 50\n50 40 50\n50 50 60\n"
             "3 0 1 2\n3 1 0 3\n3 0 1 4\n3 0 2 4\n3 1 4 2\n3 0 4 3\n");
  expect_failure(vol() + " " + dir_ + "/nonmanifold.off --strict", 2, "non-manifold", out);
  expect_mesh_rejected("outside.off",
                       "OFF\n4 4 0\n500 0 0\n501 0 0\n500 1 0\n500 0 1\n"
                       "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n",
                       "no vertex lies inside the volume", out);
  expect_mesh_rejected("noend.ply", "ply\nformat ascii 1.0\nelement vertex 3\n", "end_header", out);
  write_text(dir_ + "/ndims.mha",
             "ObjectType = Image\nNDims = -3\nDimSize = 2 2 2\n"
             "ElementType = MET_FLOAT\nElementDataFile = LOCAL\n");
  expect_failure(dir_ + "/ndims.mha " + mesh(), 2, "NDims", out);
  expect_failure(vol() + " " + mesh() + " --quality 7", 1, "quality", out);
  expect_failure(vol() + " " + mesh() + " --steps ED,XX", 1, "XX", out);
  expect_failure(vol() + " " + mesh() + " --no-such-flag", 1, "no-such-flag", out);
  expect_failure(vol() + " " + mesh(), 2, "does not exist", dir_ + "/no/dir/out.off");
  expect_failure(vol() + " " + mesh(), 1, "unsupported output", dir_ + "/out.xyz");
}

TEST_F(Cli, NeverOverwritesAnInput) {
  const std::string before = read_text(mesh());
  const auto r = run_refine_mesh(vol() + " " + mesh() + " -o " + mesh());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(read_text(mesh()), before);
}

TEST_F(Cli, FailedWriteLeavesExistingOutputIntact) {
  const std::string out = dir_ + "/existing.off";
  write_text(out, "precious");
  // A 2-block file-size limit makes the write fail with EFBIG (SIGXFSZ ignored), as a full
  // disk would.
  const char* bin = refine_mesh_path();
  const std::string cmd = "sh -c \"ulimit -f 2; trap '' XFSZ; exec " + std::string(bin) + " " +
                          vol() + " " + mesh() + " -q -o " + out + "\" 2>&1";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(read_text(out), "precious");
  // The output streams to its temporary file while it is formed: that file goes too.
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_NE(entry.path().filename().string().rfind(".refine-mesh-", 0), 0u) << entry.path();
}

TEST_F(Cli, StartsFromAThresholdOrALabelMap) {
  const std::string out = dir_ + "/from_threshold.off", report = dir_ + "/from_threshold.json";
  auto r = run_refine_mesh(vol() + " --init-threshold 50 --quality 0.95 --min-angle 30 -o " + out +
                           " --report " + report);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("iso-surface of"), std::string::npos) << r.output;
  EXPECT_TRUE(file_exists(out));
  const nlohmann::json json = nlohmann::json::parse(read_text(report));
  EXPECT_EQ(json["topology_after"]["genus"], 0);
  EXPECT_EQ(json["topology_after"]["boundary_loops"], 0);
  EXPECT_EQ(json["parameters"]["init_threshold"], 50);
  // Topology control: the sphere's mask is one object without handles or cavities.
  EXPECT_NE(r.output.find("after topology control"), std::string::npos) << r.output;
  const auto& init = json["init_surface"];
  EXPECT_EQ(init["mask_before"]["surfaces"], 1);
  EXPECT_EQ(init["mask_before"]["genus"], 0);
  EXPECT_EQ(init["mask_after"], init["mask_before"]);
  EXPECT_EQ(init["cavities_filled"], 0);
  EXPECT_EQ(json["parameters"]["init_keep_cavities"], false);
  EXPECT_EQ(json["parameters"]["init_close_mm"], 0);

  ASSERT_EQ(run_make_phantom("-o " + dir_ + "/labels.nrrd --contrast 3 --short").exit_code, 0);
  const std::string from_labels = dir_ + "/from_labels.ply";
  r = run_refine_mesh(vol() + " --init-labels " + dir_ + "/labels.nrrd --label 3 -o " +
                      from_labels);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(file_exists(from_labels));
  expect_failure(vol() + " --init-labels " + dir_ + "/labels.nrrd --label 7", 2, "label 7",
                 dir_ + "/no_label.off");
  expect_failure(vol() + " --init-threshold 1000", 2, "no voxel", dir_ + "/nothing.off");
  expect_failure(vol() + " " + mesh() + " --init-threshold 50", 1, "exactly one",
                 dir_ + "/both.off");
  expect_failure(vol() + " --init-labels " + dir_ + "/labels.nrrd", 1, "--label",
                 dir_ + "/nolabel.off");
  expect_failure(vol(), 1, "exactly one", dir_ + "/none.off");
}

// A CT-like shell: its cavity is filled by default (one surface), kept with
// --init-keep-cavities (the inner wall too, with --init-components all).
TEST_F(Cli, CavitiesAreFilledUnlessKept) {
  ASSERT_EQ(run_make_phantom("-o " + dir_ +
                             "/shell.nrrd --shape shell --size 56 56 56 --radius 20 "
                             "--wall 3 --contrast 1000 --cavity 300")
                .exit_code,
            0);
  for (const bool keep : {false, true}) {
    SCOPED_TRACE(keep);
    const std::string report = dir_ + "/cavity.json";
    const auto r =
        run_refine_mesh(dir_ + "/shell.nrrd --init-threshold 500 --init-components all" +
                        std::string(keep ? " --init-keep-cavities" : "") +
                        " --steps ES --psf 0 -q -o " + dir_ + "/cavity.off --report " + report);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json json = nlohmann::json::parse(read_text(report));
    EXPECT_EQ(json["init_surface"]["mask_before"]["cavities"], 1);
    EXPECT_EQ(json["init_surface"]["mask_after"]["surfaces"], keep ? 2 : 1);
    EXPECT_EQ(json["init_surface"]["cavities_filled"], keep ? 0 : 1);
    EXPECT_EQ(json["topology_before"]["components"], keep ? 2 : 1);
    EXPECT_EQ(json["parameters"]["init_keep_cavities"], keep);
  }
}

TEST_F(Cli, UnreachableAngleTargetExitsThreeNamingIt) {
  const std::string out = dir_ + "/angle.off";
  const auto r = run_refine_mesh(vol() + " " + mesh() + " --remesh --min-angle 55 -o " + out);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("min angle"), std::string::npos) << r.output;
  EXPECT_TRUE(file_exists(out));
}

namespace {

// What VTK's own readers (python3-vtk9) see in a file, as the JSON tests/vtk_read_back.py
// prints; empty when VTK is not installed.
std::string vtk_sees(const std::string& path) {
  return run_command("/usr/bin/python3 " + std::string(TESTS_DIR) + "/vtk_read_back.py " + path)
      .output;
}

}  // namespace

// The first point VTK reports in vtk_sees' JSON.
std::array<double, 3> first_point(const std::string& seen) {
  std::array<double, 3> p{NAN, NAN, NAN};
  const auto at = seen.find("\"first_point\": [");
  if (at != std::string::npos)
    std::sscanf(seen.c_str() + at + 16, "%lf, %lf, %lf", &p[0], &p[1], &p[2]);
  return p;
}

TEST_F(Cli, EveryOutputFormatReadsBackInVtkWithArraysAndSpace) {
  if (run_command("/usr/bin/python3 -c 'import vtk'").exit_code != 0)
    GTEST_SKIP() << "python3-vtk9 is not installed (the test command of .ci/build.sh installs it)";
  for (const std::string ext : {".vtk", ".vtp", ".ply", ".stl", ".obj"}) {
    SCOPED_TRACE(ext);
    std::array<double, 3> p[2];
    for (int k = 0; k < 2; ++k) {
      const std::string space = k ? "ras" : "lps";
      const std::string out = dir_ + "/formats_" + space + ext;
      const auto r = run_refine_mesh(vol() + " " + mesh() + " --steps ED --quality 0.5 -q " +
                                     "--output-space " + space + " -o " + out);
      ASSERT_EQ(r.exit_code, 0) << r.output;
      const std::string seen = vtk_sees(out);
      EXPECT_NE(seen.find("\"points\": 642"), std::string::npos) << seen;
      EXPECT_NE(seen.find("\"cells\": 1280"), std::string::npos) << seen;
      p[k] = first_point(seen);
      if (ext == ".vtk" || ext == ".vtp") {
        for (const char* array : {"edge_strength", "edge_status", "held_back", "distance_moved",
                                  "q_area", "min_angle_deg"})
          EXPECT_NE(seen.find(array), std::string::npos) << array << " in " << seen;
        EXPECT_NE(seen.find(k ? "RAS" : "LPS"), std::string::npos) << seen;
      } else {  // our own reader finds the tag
        std::optional<refine::CoordinateSpace> tag;
        read_mesh(out, &tag);
        ASSERT_TRUE(tag.has_value());
        EXPECT_EQ(*tag, k ? refine::CoordinateSpace::RAS : refine::CoordinateSpace::LPS);
      }
    }
    // RAS is LPS with the first two axes negated (float formats: 1e-5 mm).
    EXPECT_NEAR(p[1][0], -p[0][0], 1e-5);
    EXPECT_NEAR(p[1][1], -p[0][1], 1e-5);
    EXPECT_NEAR(p[1][2], p[0][2], 1e-5);
  }
}

TEST_F(Cli, RasTaggedInputIsConvertedToLps) {
  // The phantom's mesh in RAS, tagged as Slicer tags it: the same run as the LPS original.
  TriangleSoup ras = read_mesh(mesh());
  refine::convert_space(ras.positions, refine::CoordinateSpace::LPS, refine::CoordinateSpace::RAS);
  MeshWriteOptions wo;
  wo.space = refine::CoordinateSpace::LPS;  // written as is, then tagged by hand below
  const std::string plain = dir_ + "/ras_plain.ply";
  write_mesh(ras, plain, wo);
  std::string text = read_text(plain);
  text.replace(text.find("SPACE=LPS"), 9, "SPACE=RAS");
  const std::string tagged = dir_ + "/ras_tagged.ply";
  write_text(tagged, text);
  const auto a =
      run_refine_mesh(vol() + " " + mesh() + " --steps ED --quality 0.5 -q -o " + dir_ + "/a.off");
  const auto b =
      run_refine_mesh(vol() + " " + tagged + " --steps ED --quality 0.5 -q -o " + dir_ + "/b.off");
  const auto c = run_refine_mesh(
      vol() + " " + plain + " --mesh-space ras --steps ED --quality 0.5 -q -o " + dir_ + "/c.off");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const TriangleSoup ma = read_mesh(dir_ + "/a.off"), mb = read_mesh(dir_ + "/b.off"),
                     mc = read_mesh(dir_ + "/c.off");
  for (std::size_t v = 0; v < ma.positions.size(); ++v) {
    EXPECT_LT(norm(ma.positions[v] - mb.positions[v]), 1e-9);
    EXPECT_LT(norm(ma.positions[v] - mc.positions[v]), 1e-9);
  }
  // Untagged RAS read as LPS lies outside the volume: refused, not silently misplaced.
  expect_failure(vol() + " " + plain, 2, "no vertex lies inside the volume", dir_ + "/wrong.off");
}

TEST_F(Cli, SlicerModuleDescriptionAndInvocation) {
  const auto xml = run_refine_mesh("--xml");
  EXPECT_EQ(xml.exit_code, 0);
  write_text(dir_ + "/module.xml", xml.output);
  // Well-formed, with the parameter kinds Slicer needs (checked by Python's own XML parser).
  const auto parsed = run_command(
      "/usr/bin/python3 -c \"import sys, xml.etree.ElementTree as E; r = E.parse('" + dir_ +
      "/module.xml').getroot(); print(' '.join(sorted({e.tag for p in r.iter('parameters') for "
      "e in p if e.tag != 'label'})), [g.get('fileExtensions') for g in r.iter('geometry')])\"");
  EXPECT_EQ(parsed.exit_code, 0) << parsed.output;
  EXPECT_NE(parsed.output.find("boolean file float geometry image integer"), std::string::npos)
      << parsed.output;
  EXPECT_NE(parsed.output.find("['.ply', '.vtk']"), std::string::npos) << parsed.output;
  // As Slicer calls it: every parameter with its value, defaults included, progress tags.
  TriangleSoup m = read_mesh(mesh());
  MeshWriteOptions wo;
  wo.binary = true;  // Slicer hands models over as binary PLY
  write_mesh(m, dir_ + "/slicer_in.ply", wo);
  const auto r = run_refine_mesh(vol() + " " + dir_ + "/slicer_in.ply --output " + dir_ +
                                 "/slicer_out.vtk --quality 0.8 --min-angle 0 --edge-length 0 "
                                 "--max-distance 0 --psf 0 --threads 0 --progress slicer");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto start = r.output.find("<filter-start>"), progress = r.output.find("<filter-progress>"),
             end = r.output.find("<filter-end>");
  EXPECT_NE(start, std::string::npos);
  EXPECT_LT(start, progress);
  EXPECT_LT(progress, end);
  EXPECT_NE(end, std::string::npos);
  EXPECT_NE(read_text(dir_ + "/slicer_out.vtk").find("SPACE=LPS"), std::string::npos);
}

TEST_F(Cli, LogProgressNeverWritesCarriageReturns) {
  const auto r =
      run_refine_mesh(vol() + " " + mesh() + " --progress log -o " + dir_ + "/progress.off");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find('\r'), std::string::npos);
  // A bar asked for explicitly is a bar, even when redirected.
  const auto bar =
      run_refine_mesh(vol() + " " + mesh() + " --progress bar -o " + dir_ + "/progress_bar.off");
  EXPECT_NE(bar.output.find('\r'), std::string::npos);
}

TEST_F(Cli, ReportCarriesProvenanceAndFollowsItsSchema) {
  if (run_command("/usr/bin/python3 -c 'import jsonschema'").exit_code != 0)
    GTEST_SKIP() << "python3-jsonschema is not installed (the test command installs it)";
  const std::string schema = std::string(TESTS_DIR) + "/../src/refine/protocol/report.schema.json";
  for (const std::string& extra : std::vector<std::string>{
           " " + mesh(), " " + mesh() + " --remesh --min-angle 25",
           " " + mesh() + " --steps ED,ES,ST,RM,ED", " --init-threshold 50 --init-close 1"}) {
    SCOPED_TRACE(extra);
    const std::string report = dir_ + "/schema.json";
    const auto r =
        run_refine_mesh(vol() + extra + " -q -o " + dir_ + "/schema.off --report " + report);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;
    const auto v =
        run_command("/usr/bin/python3 -c \"import json, jsonschema; s = json.load(open('" + schema +
                    "')); jsonschema.Draft202012Validator.check_schema(s); "
                    "jsonschema.validate(json.load(open('" +
                    report + "')), s); print('valid')\"");
    EXPECT_NE(v.output.find("valid"), std::string::npos) << v.output;
    // The volume's digest is the file's SHA-256 (coreutils' sha256sum agrees).
    const auto sum = run_command("sha256sum " + vol());
    EXPECT_EQ(nlohmann::json::parse(read_text(report))["inputs"][0]["sha256"],
              sum.output.substr(0, 64));
  }
}

TEST(Install, InstallsToolsManPageAndBuildsADebWithItsDependencies) {
  const std::string dir = scratch_dir("install");
  const auto inst =
      run_command("cmake --install " + std::string(BUILD_DIR) + " --prefix " + dir + "/prefix");
  ASSERT_EQ(inst.exit_code, 0) << inst.output;
  for (const char* f : {"bin/refine-mesh", "bin/make-phantom", "share/man/man1/refine-mesh.1",
                        "share/refine-mesh/report.schema.json"})
    EXPECT_TRUE(file_exists(dir + "/prefix/" + f)) << f;
  EXPECT_NE(read_text(dir + "/prefix/share/man/man1/refine-mesh.1").find(".SH EXIT STATUS"),
            std::string::npos);
  const auto pack = run_command("cd " + std::string(BUILD_DIR) + " && cpack -B " + dir + "/pkg");
  ASSERT_EQ(pack.exit_code, 0) << pack.output;
  const auto info = run_command("dpkg-deb -I " + dir + "/pkg/refine-mesh_*.deb");
  for (const char* dep : {"libinsighttoolkit5.2", "libopenmesh1", "libspdlog1.10"})
    EXPECT_NE(info.output.find(dep), std::string::npos) << dep << " in " << info.output;
  // The package installs and its tool runs (root machines only; removed again afterwards).
  if (::geteuid() != 0) GTEST_SKIP() << "installing a .deb needs root";
  const auto install = run_command("dpkg -i " + dir + "/pkg/refine-mesh_*.deb");
  ASSERT_EQ(install.exit_code, 0) << install.output;
  const auto version = run_command("/usr/bin/refine-mesh --version");
  EXPECT_EQ(version.exit_code, 0) << version.output;
  EXPECT_NE(version.output.find("refine-mesh"), std::string::npos);
  run_command("dpkg -r refine-mesh");
}

TEST_F(Cli, SlicerXmlIsValidAndNamesOnlyRealOptions) {
  const std::string path = dir_ + "/module_lint.xml";
  write_text(path, run_refine_mesh("--xml").output);
  if (run_command("xmllint --version").exit_code != 0)
    GTEST_SKIP() << "xmllint (libxml2-utils) is not installed (the test command installs it)";
  const auto lint = run_command("xmllint --noout " + path);
  EXPECT_EQ(lint.exit_code, 0) << lint.output;
  // Every flag Slicer will pass is one --help lists.
  const std::string help = run_refine_mesh("--help").output, xml = read_text(path);
  int flags = 0;
  for (std::size_t at = xml.find("<longflag>"); at != std::string::npos;
       at = xml.find("<longflag>", at + 1)) {
    const auto end = xml.find("</longflag>", at);
    const std::string flag = "--" + xml.substr(at + 10, end - at - 10);
    EXPECT_NE(help.find(flag), std::string::npos) << flag;
    ++flags;
  }
  EXPECT_GE(flags, 12);
}

TEST_F(Cli, SnakemakeWorkflowOverThreePhantoms) {
  if (run_command("snakemake --version").exit_code != 0)
    GTEST_SKIP() << "snakemake is not installed (the test command installs it)";
  const std::string root = scratch_dir("workflow");
  std::filesystem::create_directories(root + "/scans");
  for (int i = 1; i <= 3; ++i)
    ASSERT_EQ(run_make_phantom("-o " + root + "/scans/sub-0" + std::to_string(i) + ".nrrd --mesh " +
                               root + "/scans/sub-0" + std::to_string(i) + ".ply --radius " +
                               std::to_string(9 + i) + " --seed " + std::to_string(i))
                  .exit_code,
              0);
  const auto r =
      run_command("cd " + root + " && snakemake -s " + std::string(TESTS_DIR) +
                  "/../apps/workflow/Snakefile -j 2 -q --config scans=" + root +
                  "/scans out=" + root + "/derivatives refine_mesh=" + refine_mesh_path());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string out = root + "/derivatives/refine-mesh/";
  for (int i = 1; i <= 3; ++i) {
    const std::string s = "sub-0" + std::to_string(i);
    EXPECT_TRUE(file_exists(out + s + "_desc-refined_mesh.vtk")) << s;
    EXPECT_TRUE(file_exists(out + s + "_desc-refined_report.json")) << s;
  }
  EXPECT_NE(read_text(out + "dataset_description.json").find("\"GeneratedBy\""), std::string::npos);
  const std::string csv = read_text(out + "reports.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;  // header + three rows
  // A QC page per scan and the batch index over them, a row each.
  const std::string index = read_text(out + "qc/index.html");
  int rows = 0;
  for (std::size_t at = index.find("<tr class=\"ok\""); at != std::string::npos;
       at = index.find("<tr class=\"ok\"", at + 1))
    ++rows;
  EXPECT_EQ(rows, 3) << index.substr(0, 2000);
  for (int i = 1; i <= 3; ++i)
    EXPECT_TRUE(file_exists(out + "qc/sub-0" + std::to_string(i) + "/index.html")) << i;
}

TEST_F(Cli, ReadsLegacyVtkAsParaViewAndSlicerWriteIt) {
  if (run_command("/usr/bin/python3 -c 'import vtk'").exit_code != 0)
    GTEST_SKIP() << "python3-vtk9 is not installed (the test command of .ci/build.sh installs it)";
  const TriangleSoup original = read_mesh(mesh());
  const std::string ply = dir_ + "/for_vtk.ply";
  write_mesh(original, ply, MeshWriteOptions{});
  for (const char* version : {"42", "51"})
    for (const char* type : {"ASCII", "Binary"}) {
      SCOPED_TRACE(std::string(version) + " " + type);
      const std::string out = dir_ + "/written_by_vtk_" + version + type + ".vtk";
      const auto w = run_command(
          "/usr/bin/python3 -c \"import vtk; r = vtk.vtkPLYReader(); r.SetFileName('" + ply +
          "'); w = vtk.vtkPolyDataWriter(); w.SetInputConnection(r.GetOutputPort()); "
          "w.SetFileVersion(" +
          version + "); w.SetFileTypeTo" + type +
          "(); w.SetHeader('vtk output SPACE=RAS'); w.SetFileName('" + out + "'); w.Write()\"");
      ASSERT_EQ(w.exit_code, 0) << w.output;
      std::optional<refine::CoordinateSpace> tag;
      const TriangleSoup back = read_mesh(out, &tag);
      ASSERT_EQ(back.positions.size(), original.positions.size());
      ASSERT_EQ(back.triangles.size(), original.triangles.size());
      EXPECT_EQ(back.triangles, original.triangles);
      for (std::size_t v = 0; v < back.positions.size(); ++v)
        EXPECT_LT(norm(back.positions[v] - original.positions[v]), 1e-4);  // VTK writes float
      ASSERT_TRUE(tag.has_value());
      EXPECT_EQ(*tag, refine::CoordinateSpace::RAS);
    }
}

// An object the scan cuts, as marching cubes leaves it: open where the scan ends. The run
// closes it with a cap in the border plane (marked scan_cap in .vtk, counted in the report)
// and ED leaves the cap where it is; --keep-holes leaves it open.
TEST_F(Cli, ObjectCutByTheScanIsCappedUnlessHolesAreKept) {
  const std::string vol = dir_ + "/cut.nrrd", open = dir_ + "/cut_open.off";
  ASSERT_EQ(run_make_phantom("-o " + vol +
                             " --size 40 40 30 --spacing 1 1 1.5 --origin 3 -2 5 --centre 23 18 "
                             "9 --radius 8")
                .exit_code,
            0);
  // A clean sphere mesh without what lies below the first slice (z = 5): the scan never saw it.
  TriangleSoup m = refine::testing::sphere_soup({23, 18, 9}, 8, 3), cut{m.positions, {}};
  for (const auto& t : m.triangles)
    if (m.positions[t[0]].z >= 5 && m.positions[t[1]].z >= 5 && m.positions[t[2]].z >= 5)
      cut.triangles.push_back(t);
  refine::write_mesh(cut, open);
  const std::string out = dir_ + "/capped.vtk", report = dir_ + "/capped.json";
  auto r =
      run_refine_mesh(vol + " " + open + " --steps ED,ES,S,ED -o " + out + " --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("capped where the scan cuts the object"), std::string::npos) << r.output;
  const nlohmann::json json = nlohmann::json::parse(read_text(report));
  EXPECT_EQ(json["repair"]["holes_capped_at_scan_border"], 1);
  EXPECT_EQ(json["repair"]["holes_left_open"], 0);
  const int added = json["repair"]["hole_vertices_added"];
  EXPECT_GT(added, 0);
  EXPECT_NE(read_text(out).find("scan_cap"), std::string::npos);
  const TriangleSoup capped = read_mesh(out);
  EXPECT_TRUE(refine::summarize_topology(capped).closed());
  // The cap's vertices are still in the border plane after two EDs and a smoothing: half a
  // voxel (or one or two) below the first slice.
  int in_plane = 0;
  for (const auto& p : capped.positions)
    for (double off : {0.5, 1.0, 2.0}) in_plane += std::abs(p.z - (5 - 1.5 * off)) < 1e-6;
  EXPECT_GE(in_plane, added);

  const std::string kept = dir_ + "/kept.off";
  r = run_refine_mesh(vol + " " + open + " --steps ED --keep-holes -o " + kept);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(refine::summarize_topology(read_mesh(kept)).closed());
}

TEST_F(Cli, AnInputThatCrossesItselfThroughAThinHandleLosesItUnlessCutHandlesOff) {
  // A torus whose tube is three edges round, one vertex of its thinnest ring pushed 4 mm
  // through the far side (as decimation pushes a thin tube's sides through each other): no
  // untangling step within D mends it, and every cut around the crossing severs the tube.
  ASSERT_EQ(run_make_phantom("-o " + dir_ +
                             "/torus.nrrd --shape torus --radius 10 --minor 2 --size 40 40 40 "
                             "--origin -20 -20 -20")
                .exit_code,
            0);
  TriangleSoup torus = refine::testing::three_edge_torus(24, 2.0, 1.0);
  const refine::Vec3 centre = (torus.positions[0] + torus.positions[1] + torus.positions[2]) / 3.0;
  torus.positions[0] = centre + (centre - torus.positions[0]) * 3.0;
  const std::string mesh_path = dir_ + "/folded_torus.off";
  write_mesh(torus, mesh_path);
  for (const bool off : {false, true}) {
    SCOPED_TRACE(off);
    const std::string report = dir_ + "/folded_torus.json";
    const auto r = run_refine_mesh(dir_ + "/torus.nrrd " + mesh_path + " --quality 0.5 -q -o " +
                                   dir_ + "/folded_torus_out.off --report " + report +
                                   (off ? " --cut-handles off" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json json = nlohmann::json::parse(read_text(report));
    const nlohmann::json& changes = json["topology_changes"];
    EXPECT_EQ(changes["handles_cut"], off ? 0 : 1);
    EXPECT_EQ(changes["handles_cut_before_protocol"], off ? 0 : 1);
    EXPECT_EQ(json["topology_before"]["genus"], off ? 1 : 0);
    EXPECT_EQ(json["topology_after"]["genus"], off ? 1 : 0);
    EXPECT_EQ(json["self_intersections"]["after"] > 0, off);
  }
}
