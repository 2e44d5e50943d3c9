// The option table (apps/refine-mesh/options.h) seen from outside: --help, the man page,
// the Slicer XML and the report's parameters name the same options, with the same defaults.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "test_support.h"

using namespace refine::testing;

namespace {

// Long flags (without "--") and lower-cased positionals as --help lists them, with the
// default CLI11 shows after '='.
std::map<std::string, std::string> help_options(const std::string& help) {
  std::map<std::string, std::string> out;
  std::istringstream in(help);
  // "  --quality FLOAT:[0.01, 0.99]=0.8", "  --mesh-space TEXT:{auto,lps,ras}=auto", "  --binary"
  const std::regex flag(
      R"(^  (?:-\w,)?--([a-z][a-z-]*)(?: [A-Z]+(?::(?:\[[^\]]*\]|\{[^}]*\}|[^ =\[{]+))?(?:=(\S+))?)?)");
  const std::regex positional(R"(^  ([A-Z]+) )");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, flag))
      out[m[1]] = m[2];
    else if (std::regex_search(line, m, positional)) {
      std::string name = m[1];
      for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      out[name] = "";
    }
  }
  for (const char* meta : {"help", "version", "xml"}) out.erase(meta);
  return out;
}

// The parameters of the Slicer XML as JSON (Python's own XML parser reads it).
nlohmann::json slicer_parameters(const std::string& xml_path) {
  const auto r = run_command(
      "/usr/bin/python3 -c \"import json, xml.etree.ElementTree as E\n"
      "out = []\n"
      "for p in E.parse('" +
      xml_path +
      "').getroot().iter('parameters'):\n"
      "  for e in p:\n"
      "    if e.tag == 'label': continue\n"
      "    out.append({'tag': e.tag, 'name': e.findtext('name'), 'flag': e.findtext('longflag'),\n"
      "                'default': e.findtext('default'),\n"
      "                'elements': [x.text for x in e.findall('element')]})\n"
      "print(json.dumps(out))\"");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return nlohmann::json::parse(r.output);
}

// What --help calls an option, for a report key: the key itself with '-' for '_', or that
// without a unit suffix.
std::string flag_of(const std::string& key, const std::map<std::string, std::string>& help) {
  std::string flag = key;
  for (char& c : flag)
    if (c == '_') c = '-';
  if (help.count(flag)) return flag;
  for (const std::string unit : {"-mm", "-deg"})
    if (flag.size() > unit.size() &&
        flag.compare(flag.size() - unit.size(), unit.size(), unit) == 0 &&
        help.count(flag.substr(0, flag.size() - unit.size())))
      return flag.substr(0, flag.size() - unit.size());
  return "";
}

}  // namespace

TEST(CliOptions, HelpManPageSlicerXmlAndReportListTheSameOptions) {
  const std::string dir = scratch_dir("cli_options");
  const auto help_run = run_refine_mesh("--help");
  ASSERT_EQ(help_run.exit_code, 0);
  const auto help = help_options(help_run.output);
  ASSERT_GE(help.size(), 30u) << help_run.output;

  // The report: every option under its key, nothing else but the scales D gives.
  ASSERT_EQ(run_make_phantom("-o " + dir + "/s.nrrd --mesh " + dir + "/m.off").exit_code, 0);
  const auto run = run_refine_mesh(dir + "/s.nrrd " + dir + "/m.off --steps ED -q -o " + dir +
                                   "/out.off --report " + dir + "/r.json");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json params = nlohmann::json::parse(read_text(dir + "/r.json"))["parameters"];
  std::map<std::string, std::string> key_of;  // flag -> report key
  for (const auto& [key, value] : params.items()) {
    if (key == "scales_mm") continue;
    const std::string flag = flag_of(key, help);
    EXPECT_FALSE(flag.empty()) << "report key " << key << " is no option of --help";
    EXPECT_TRUE(key_of.emplace(flag, key).second) << flag << " reported twice";
  }
  for (const auto& [flag, default_text] : help)
    EXPECT_TRUE(key_of.count(flag)) << "--" << flag << " is not in the report";
  EXPECT_EQ(params["init_threshold"], nullptr);
  EXPECT_EQ(params["psf"], "auto");

  // The man page (built from the same table) has every option, and groff reads it cleanly.
  const std::string man = read_text(std::string(BUILD_DIR) + "/refine-mesh.1");
  EXPECT_EQ(man, run_refine_mesh("--man").output);
  for (const auto& [flag, default_text] : help) {
    std::string roff, upper;
    for (char c : flag) {
      roff += c == '-' ? std::string("\\-") : std::string(1, c);
      upper += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    EXPECT_TRUE(man.find("\\fB\\-\\-" + roff + "\\fR") != std::string::npos ||
                man.find(".TP\n\\fI" + upper + "\\fR") != std::string::npos)
        << flag << " is not in the man page";
  }
  if (run_command("groff --version").exit_code == 0) {
    const auto groff =
        run_command("groff -man -ww -z " + std::string(BUILD_DIR) + "/refine-mesh.1");
    EXPECT_EQ(groff.exit_code, 0);
    EXPECT_TRUE(groff.output.empty()) << groff.output;
  }

  // Slicer: every parameter is an option of --help with the same default and a report value
  // of its type; the options left out are those a Slicer panel has no use for.
  write_text(dir + "/module.xml", run_refine_mesh("--xml").output);
  std::set<std::string> in_slicer;
  for (const auto& p : slicer_parameters(dir + "/module.xml")) {
    const std::string flag = p["flag"].is_null() ? p["name"] : p["flag"];
    SCOPED_TRACE(flag);
    ASSERT_TRUE(key_of.count(flag));
    in_slicer.insert(flag);
    const std::string tag = p["tag"];
    const nlohmann::json& value = params[key_of.at(flag)];
    if (tag == "float" || tag == "integer") {
      EXPECT_TRUE(value.is_number()) << value;
    }
    if (tag == "boolean") {
      EXPECT_TRUE(value.is_boolean()) << value;
    }
    if (tag == "string-enumeration") {
      EXPECT_TRUE(value.is_string()) << value;
      const auto& names = p["elements"];
      EXPECT_NE(std::find(names.begin(), names.end(), p["default"]), names.end());
    }
    if (!p["default"].is_null() && tag != "boolean") {
      EXPECT_EQ(help.at(flag), p["default"]);
    }
  }
  // Not in Slicer: starts without a MESH (Slicer always passes one), outputs Slicer does not
  // load, console and safety switches, and the finest scale (its default is no number).
  const std::set<std::string> cli_only = {"qc",
                                          "progress",
                                          "mesh-space",
                                          "output-space",
                                          "steps",
                                          "init-threshold",
                                          "init-labels",
                                          "label",
                                          "init-components",
                                          "init-keep-cavities",
                                          "init-close",
                                          "init-open",
                                          "final-sigma",
                                          "max-voxels",
                                          "allow-data-file-anywhere",
                                          "binary",
                                          "quiet",
                                          "verbose"};
  for (const auto& [flag, default_text] : help)
    EXPECT_EQ(in_slicer.count(flag), cli_only.count(flag) ? 0u : 1u) << "--" << flag;
}

// A value outside an option's range is refused naming the option and the range; an integer
// option refuses a fraction.
TEST(CliOptions, RangesAndTypesAreChecked) {
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"--quality 0.995", "[0.01, 0.99]"},
           {"--psf -1", "expected auto, a sigma in mm"},
           {"--max-cycles 2.5", "max-cycles"},
           {"--min-angle x", "not a number"},
           {"--edge-mode fast", "edge-mode"},
           {"--init-close -1", "init-close"},
           {"--init-open x", "not a number"},
           {"--cut-handles sometimes", "--cut-handles takes auto, off or a length"},
           {"--cut-handles -2", "--cut-handles takes auto, off or a length"},
           // Topology control shapes a threshold's surface; a given MESH is used as it is.
           {"--init-close 2", "a MESH is used as it is"},
           {"--init-keep-cavities", "a MESH is used as it is"}}) {
    SCOPED_TRACE(args);
    const auto r = run_refine_mesh("v.nrrd m.off -o out.off " + args);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
  }
  // Choices ignore case: the run gets past parsing to the missing volume.
  const auto upper = run_refine_mesh(
      "v.nrrd m.off -o out.off --edge-mode PAPER --polarity Auto --cut-handles OFF");
  EXPECT_EQ(upper.exit_code, 2) << upper.output;
  EXPECT_NE(upper.output.find("v.nrrd"), std::string::npos) << upper.output;
}
