#include "slicer_xml.h"

#include <algorithm>
#include <sstream>

#include "options.h"

namespace refine {
namespace {

std::string escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

// A Slicer parameter name is an identifier: the long flag in camelCase, a positional in
// lower case.
std::string parameter_name(const Option& o) {
  if (o.positional()) return o.report_key();
  std::string name;
  bool up = false;
  for (char c : o.long_flag()) {
    if (c == '-') {
      up = true;
      continue;
    }
    name += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    up = false;
  }
  return name;
}

std::string element_tag(const Option& o) {
  if (!o.slicer->tag.empty()) return o.slicer->tag;
  if (o.is_flag()) return "boolean";
  if (o.choice()) return "string-enumeration";
  if (std::holds_alternative<double& (*)(RunConfig&)>(o.target)) return "float";
  if (std::holds_alternative<std::string& (*)(RunConfig&)>(o.target)) return "string";
  return "integer";
}

void write_parameter(std::ostream& x, const Option& o, int& index) {
  const SlicerElement& e = *o.slicer;
  const std::string tag = element_tag(o);
  x << "    <" << tag;
  if (!e.extensions.empty()) x << " fileExtensions=\"" << e.extensions << "\"";
  x << ">\n      <name>" << parameter_name(o) << "</name>\n      <label>" << escaped(e.label)
    << "</label>\n";
  if (!e.channel.empty()) x << "      <channel>" << e.channel << "</channel>\n";
  // Slicer hands the indexed parameters over in order, before the flags.
  if (o.positional())
    x << "      <index>" << index++ << "</index>\n";
  else
    x << "      <longflag>" << o.long_flag() << "</longflag>\n";
  if (o.is_flag()) x << "      <default>false</default>\n";
  if (!o.default_value.empty()) x << "      <default>" << o.default_value << "</default>\n";
  if (const Choice* ch = o.choice())
    for (const std::string& name : ch->names) x << "      <element>" << name << "</element>\n";
  // Slicer makes a slider of a bounded number; a one-sided bound stays a plain entry field,
  // the command line checks it.
  if (o.minimum && o.maximum) {
    x << "      <constraints><minimum>" << number_text(*o.minimum) << "</minimum><maximum>"
      << number_text(*o.maximum) << "</maximum>";
    if (!e.step.empty()) x << "<step>" << e.step << "</step>";
    x << "</constraints>\n";
  }
  x << "      <description><![CDATA[" << one_line(o.help) << "]]></description>\n    </" << tag
    << ">\n";
}

}  // namespace

// Slicer passes flags as --flag value and booleans as bare flags, volumes as temporary .nrrd
// and models as files of the listed extension, in LPS tagged SPACE=LPS; the indexed
// parameters are the positional VOLUME and MESH.
std::string slicer_module_xml() {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<executable>\n"
       "  <category>Surface Models</category>\n  <title>Refine Mesh</title>\n"
       "  <description><![CDATA["
    << one_line(kProgramDescription)
    << "]]></description>\n  <version>" REFINE_VERSION
       "</version>\n"
       "  <license>see the project's README</license>\n"
       "  <contributor>refine-mesh developers</contributor>\n";
  std::vector<const SlicerGroup*> groups;
  for (const Option& o : refine_mesh_options())
    if (o.slicer && std::find(groups.begin(), groups.end(), o.slicer->group) == groups.end())
      groups.push_back(o.slicer->group);
  int index = 0;
  for (const SlicerGroup* g : groups) {
    x << (g->advanced ? "  <parameters advanced=\"true\">\n" : "  <parameters>\n") << "    <label>"
      << escaped(g->label) << "</label>\n";
    for (const Option& o : refine_mesh_options())
      if (o.slicer && o.slicer->group == g) write_parameter(x, o, index);
    x << "  </parameters>\n";
  }
  x << "</executable>\n";
  return x.str();
}

}  // namespace refine
