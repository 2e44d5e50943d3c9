// What the README and the exit codes promise, checked by running the binary as users and
// other programs (3D Slicer, schedulers) run it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "refine/core/atomic_file.h"
#include "refine/mesh/mesh_checks.h"
#include "refine/mesh/mesh_io.h"
#include "refine/mesh/topology.h"
#include "refine/quality/quality.h"
#include "test_support.h"

using namespace refine;
using namespace refine::testing;

namespace {

class Contract : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch_dir("contract");
    phantom_ = run_make_phantom("-o " + dir_ + "/sphere.nrrd --mesh " + dir_ + "/init.off");
  }
  void SetUp() override { ASSERT_EQ(phantom_.exit_code, 0) << phantom_.output; }
  static std::string vol() { return dir_ + "/sphere.nrrd"; }
  static std::string mesh() { return dir_ + "/init.off"; }
  static std::string dir_;
  static CommandResult phantom_;
};
std::string Contract::dir_;
CommandResult Contract::phantom_;

}  // namespace

// Slicer runs a CLI module with every parameter of its XML at its default (booleans only
// when true); that invocation must work as it is, whatever the defaults are.
TEST_F(Contract, SlicerInvocationWithEveryDefaultSucceeds) {
  const auto xml = run_refine_mesh("--xml");
  ASSERT_EQ(xml.exit_code, 0);
  write_text(dir_ + "/module.xml", xml.output);
  const auto args = run_command(
      "/usr/bin/python3 -c \"import xml.etree.ElementTree as E\n"
      "r = E.parse('" +
      dir_ +
      "/module.xml').getroot()\nout = []\n"
      "for p in r.iter('parameters'):\n"
      "  for e in p:\n"
      "    f, d = e.findtext('longflag'), e.findtext('default')\n"
      "    if f is None or d is None: continue\n"
      "    if e.tag == 'boolean':\n"
      "      if d == 'true': out.append('--' + f)\n"
      "    else: out += ['--' + f, d]\n"
      "print(' '.join(out))\"");
  ASSERT_EQ(args.exit_code, 0) << args.output;
  EXPECT_NE(args.output.find("--max-deviation 0"), std::string::npos) << args.output;
  EXPECT_NE(args.output.find("--smoothing"), std::string::npos) << args.output;
  const TriangleSoup m = read_mesh(mesh());
  MeshWriteOptions wo;
  wo.binary = true;
  write_mesh(m, dir_ + "/slicer_in.ply", wo);
  const std::string out = dir_ + "/slicer_out.vtk";
  std::string flags = args.output;
  while (!flags.empty() && (flags.back() == '\n' || flags.back() == ' ')) flags.pop_back();
  const auto r = run_refine_mesh(vol() + " " + dir_ + "/slicer_in.ply --output " + out + " " +
                                 flags + " --progress slicer");
  EXPECT_EQ(r.exit_code, 0) << flags << "\n" << r.output;
  EXPECT_TRUE(file_exists(out));
  // No documentation URL that does not exist.
  EXPECT_EQ(xml.output.find("http"), std::string::npos);
}

// An explicit sequence without a target is done when it ran; with one, it is judged by it.
TEST_F(Contract, ExplicitStepsExitZeroUnlessATargetWasAsked) {
  const auto ed = run_refine_mesh(vol() + " " + mesh() + " --steps ED -o " + dir_ + "/ed.off");
  EXPECT_EQ(ed.exit_code, 0) << ed.output;
  const TriangleSoup after_ed = read_mesh(dir_ + "/ed.off");
  ASSERT_LT(measure_quality(Mesh::from_soup(after_ed, "ED output")).q_area.mean,
            0.8);  // a target would not be met
  const auto asked =
      run_refine_mesh(vol() + " " + mesh() + " --steps ED --quality 0.8 -o " + dir_ + "/ed2.off");
  EXPECT_EQ(asked.exit_code, 3) << asked.output;
  EXPECT_NE(asked.output.find("after the last step"), std::string::npos) << asked.output;
}

// Exit 0 exactly when the written mesh meets the targets; exit 3 writes the best mesh seen.
TEST_F(Contract, ExitCodeAgreesWithTheWrittenMesh) {
  for (const std::string& run :
       {std::string(" --quality 0.95 --min-angle 30 --remesh"), std::string(" --quality 0.97"),
        std::string(" --quality 0.9 --min-angle 35 --max-cycles 4"),
        std::string(" --quality 0.99 --max-cycles 3")}) {
    SCOPED_TRACE(run);
    const std::string out = dir_ + "/judged.off";
    const auto r = run_refine_mesh(vol() + " " + mesh() + run + " -o " + out);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 3) << r.output;
    const MeshQuality q = measure_quality(Mesh::from_soup(read_mesh(out), out));
    const double want_q = std::strtod(run.c_str() + run.find("--quality") + 10, nullptr);
    const auto angle_at = run.find("--min-angle");
    const double want_angle =
        angle_at == std::string::npos ? 0 : std::strtod(run.c_str() + angle_at + 12, nullptr);
    // ASCII output keeps 17 digits: the written mesh is measured as the protocol measured it.
    const bool met = q.q_area.mean >= want_q && q.min_angle_deg.min >= want_angle;
    std::printf("%s: exit %d, q %.4f, min angle %.2f\n", run.c_str(), r.exit_code, q.q_area.mean,
                q.min_angle_deg.min);
    if (r.exit_code == 0) {
      EXPECT_TRUE(met);
    }
    // With remeshing a mesh can meet both while the resolution has not settled: exit 3 says so.
    if (r.exit_code == 3 && r.output.find("resolution") == std::string::npos) {
      EXPECT_FALSE(met);
    }
  }
}

// No vertex moves farther than D, even from a mesh that starts farther than D from the edge.
TEST_F(Contract, NoVertexTravelsFartherThanD) {
  TriangleSoup m = read_mesh(mesh());
  Vec3 c;
  for (const Vec3& p : m.positions) c += p;
  c = c / static_cast<double>(m.positions.size());
  for (Vec3& p : m.positions) p = c + (p - c) * 1.8;  // the sphere's mesh scaled 1.8x
  write_mesh(m, dir_ + "/far.off", {});
  const std::string report = dir_ + "/far.json";
  const auto r = run_refine_mesh(vol() + " " + dir_ + "/far.off --steps ED --max-distance 3 -o " +
                                 dir_ + "/far_ed.vtk --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const TriangleSoup after = read_mesh(dir_ + "/far_ed.vtk");
  ASSERT_EQ(after.positions.size(), m.positions.size());
  double worst = 0;
  for (std::size_t v = 0; v < m.positions.size(); ++v)
    worst = std::max(worst, norm(after.positions[v] - m.positions[v]));
  EXPECT_LE(worst, 3 + 1e-9);
  EXPECT_GT(worst, 2.5);  // the far vertices did go towards the edge
  const nlohmann::json json = nlohmann::json::parse(read_text(report));
  EXPECT_GT(json["steps"][1]["edge_status"]["capture_limit"], 0) << json["steps"].dump();
  EXPECT_NE(r.output.find("at the capture limit"), std::string::npos) << r.output;
}

// Threads follow the CPUs the process may use (affinity), not the machine's core count.
TEST_F(Contract, ThreadsFollowTheAffinityMask) {
  if (run_command("taskset -c 0 true").exit_code != 0) GTEST_SKIP() << "taskset is missing";
  const auto r = run_command("taskset -c 0 " + std::string(refine_mesh_path()) + " " + vol() + " " +
                             mesh() + " --steps ED -o " + dir_ + "/one_cpu.off");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("1 worker thread(s)"), std::string::npos) << r.output;
}

// Parameters are written with full precision; a report or an output may not be an input or
// each other.
TEST_F(Contract, ReportKeepsFullPrecisionAndPathsStayApart) {
  const std::string report = dir_ + "/precise.json";
  const auto r = run_refine_mesh(vol() + " " + mesh() + " --steps ED --max-deviation 1e-7 -o " +
                                 dir_ + "/precise.off --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(
      nlohmann::json::parse(read_text(report))["parameters"]["max_deviation_mm"].get<double>(),
      1e-7);
  const std::string same = dir_ + "/same.off";
  const auto clash = run_refine_mesh(vol() + " " + mesh() + " -o " + same + " --report " + same);
  EXPECT_EQ(clash.exit_code, 1) << clash.output;
  EXPECT_NE(clash.output.find("same file"), std::string::npos) << clash.output;
  const auto onto_input =
      run_refine_mesh(vol() + " " + mesh() + " -o " + dir_ + "/x.off --report " + mesh());
  EXPECT_EQ(onto_input.exit_code, 1) << onto_input.output;
  EXPECT_NE(read_text(mesh()).find("OFF"), std::string::npos);  // the input is untouched
}

// SIGTERM while an output is being written: exit 143 at once, the temporary file removed, the
// existing output untouched. The parent signals the child as soon as the temporary file exists.
TEST_F(Contract, TerminationDuringAWriteLeavesNoTemporaryFile) {
  const std::string sub = dir_ + "/signal";
  std::filesystem::create_directories(sub);
  const std::string out = sub + "/kept.off";
  write_text(out, "previous result\n");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    remove_temporary_files_on_signals();
    write_file_atomically(out, [](std::ostream& o) {
      const std::string block(1 << 20, 'x');
      for (int i = 0; i < 400; ++i) o << block;  // 400 MB: the write takes a while
    });
    ::_exit(0);
  }
  bool seen = false;
  for (int i = 0; i < 60000 && !seen; ++i) {
    for (const auto& entry : std::filesystem::directory_iterator(sub))
      seen |= entry.path().filename().string().find(".tmp") != std::string::npos;
    if (!seen) ::usleep(1000);
  }
  ::kill(child, SIGTERM);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(seen) << "the temporary file never appeared";
  ASSERT_TRUE(WIFEXITED(status)) << "killed instead of exiting by itself";
  EXPECT_EQ(WEXITSTATUS(status), 143);
  EXPECT_EQ(read_text(out), "previous result\n");
  for (const auto& entry : std::filesystem::directory_iterator(sub))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
}

// The temporary name does not grow with the output's: a 250-character name works.
TEST_F(Contract, LongOutputNamesWork) {
  const std::string out = dir_ + "/" + std::string(246, 'n') + ".off";
  const auto r = run_refine_mesh(vol() + " " + mesh() + " --steps ES -q -o " + out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(file_exists(out));
}

// Checked before any work, one line naming the file or the option: an output that is a FIFO,
// a volume without any edge, kernels wider than the sampler evaluates exactly.
TEST_F(Contract, HopelessRunsAreRefusedUpFront) {
  const std::string fifo = dir_ + "/out_fifo.off";
  ASSERT_EQ(run_command("mkfifo " + fifo).exit_code, 0);
  const auto f = run_refine_mesh(vol() + " " + mesh() + " -o " + fifo);
  EXPECT_EQ(f.exit_code, 2) << f.output;
  EXPECT_NE(f.output.find("not a regular file"), std::string::npos) << f.output;
  write_text(
      dir_ + "/constant.nrrd",
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 20 20 20\nspace: "
      "left-posterior-superior\nspace directions: (1,0,0) (0,1,0) (0,0,1)\nspace origin: "
      "(40,40,40)\nencoding: ascii\n\n" +
          [] {
            std::string zeros;
            for (int i = 0; i < 8000; ++i) zeros += "7 ";
            return zeros;
          }());
  const auto c = run_refine_mesh(dir_ + "/constant.nrrd " + mesh() + " -o " + dir_ + "/c.off");
  EXPECT_EQ(c.exit_code, 2) << c.output;
  EXPECT_NE(c.output.find("no edge"), std::string::npos) << c.output;
  EXPECT_FALSE(file_exists(dir_ + "/c.off"));
  ASSERT_EQ(run_make_phantom("-o " + dir_ +
                             "/thin.nrrd --spacing 0.3 0.3 6 --size 100 100 10 "
                             "--mesh " +
                             dir_ + "/thin.off")
                .exit_code,
            0);
  const auto k = run_refine_mesh(dir_ + "/thin.nrrd " + dir_ + "/thin.off -o " + dir_ + "/k.off");
  EXPECT_EQ(k.exit_code, 1) << k.output;
  EXPECT_NE(k.output.find("--max-distance"), std::string::npos) << k.output;
  EXPECT_NE(k.output.find("resample"), std::string::npos) << k.output;
}

// --psf auto is the default: the blur is estimated, logged and reported; a given PSF (one
// sigma or one per grid axis) replaces it, and anything else is a usage error.
TEST_F(Contract, BlurIsEstimatedByDefaultAndCanBeGiven) {
  const std::string blurred = dir_ + "/blurred.nrrd";
  ASSERT_EQ(run_make_phantom("-o " + blurred + " --psf 1.2 --noise 5").exit_code, 0);
  const std::string report = dir_ + "/blur.json";
  const auto r = run_refine_mesh(blurred + " " + mesh() + " --steps ED -o " + dir_ +
                                 "/blur.off --report " + report);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("blur estimated at"), std::string::npos) << r.output;
  const auto json = nlohmann::json::parse(read_text(report));
  EXPECT_NEAR(json["blur_estimate"]["psf_sigma_mm"][0].get<double>(), 1.2, 0.15);
  EXPECT_NEAR(json["psf_used_mm"][2].get<double>(), 1.2, 0.15);
  EXPECT_EQ(json["parameters"]["psf"], "auto");

  const auto given = run_refine_mesh(blurred + " " + mesh() + " --steps ED --psf 1.2,1.2,1.1 -o " +
                                     dir_ + "/given.off --report " + dir_ + "/given.json");
  ASSERT_EQ(given.exit_code, 0) << given.output;
  EXPECT_EQ(given.output.find("blur estimated"), std::string::npos) << given.output;
  const auto given_json = nlohmann::json::parse(read_text(dir_ + "/given.json"));
  EXPECT_TRUE(given_json["blur_estimate"].is_null());
  EXPECT_EQ(given_json["psf_used_mm"][2].get<double>(), 1.1);

  const auto bad = run_refine_mesh(blurred + " " + mesh() + " --psf 1,2 -o " + dir_ + "/bad.off");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("--psf"), std::string::npos) << bad.output;
}
