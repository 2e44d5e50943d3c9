#include "man_page.h"

#include <sstream>

#include "options.h"

namespace refine {
namespace {

// Text as roff prints it: backslashes escaped, no line taken for a request.
std::string roff(const std::string& text) {
  std::string out;
  for (char c : text) out += c == '\\' ? std::string("\\e") : std::string(1, c);
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out = "\\&" + out;
  return out;
}

std::string flag(const std::string& name) {
  std::string out = "\\fB";
  for (char c : name) out += c == '-' ? std::string("\\-") : std::string(1, c);
  return out + "\\fR";
}

void write_option(std::ostream& m, const Option& o) {
  m << ".TP\n";
  if (o.positional()) {
    m << "\\fI" << o.names << "\\fR\n";
  } else {
    std::string names = o.names, line;
    for (std::size_t at = 0; at <= names.size();) {
      const std::size_t comma = std::min(names.find(',', at), names.size());
      line += (line.empty() ? "" : ", ") + flag(names.substr(at, comma - at));
      at = comma + 1;
    }
    if (!o.value_name.empty()) line += " \\fI" + o.value_name + "\\fR";
    m << line << "\n";
  }
  std::string facts;
  auto add = [&facts](const std::string& fact) { facts += (facts.empty() ? "" : "; ") + fact; };
  if (const Choice* ch = o.choice()) {
    std::string names;
    for (const std::string& n : ch->names) names += (names.empty() ? "" : ", ") + n;
    add("one of " + names);
  }
  if (o.minimum && o.maximum)
    add(number_text(*o.minimum) + " to " + number_text(*o.maximum));
  else if (o.minimum)
    add("at least " + number_text(*o.minimum));
  if (!o.default_value.empty()) add("default " + o.default_value);
  if (o.required) add("required");
  const std::string help = roff(one_line(o.help));
  m << help << (facts.empty() ? "" : " (" + facts + ")") << (help.back() == '.' ? "\n" : ".\n");
}

}  // namespace

std::string man_page() {
  std::ostringstream m;
  m << ".TH REFINE-MESH 1 \"2026\" \"refine-mesh " REFINE_VERSION "\" \"User Commands\"\n"
    << ".SH NAME\nrefine-mesh \\- " << roff(kProgramSummary) << "\n"
    << ".SH SYNOPSIS\n"
       ".B refine-mesh\n.I VOLUME MESH\n.B \\-o\n.I OUTPUT\n[\\fIOPTIONS\\fR]\n.br\n"
       ".B refine-mesh\n.I VOLUME\n.B \\-\\-init\\-threshold\n.I T\n.B \\-o\n.I OUTPUT\n"
       "[\\fIOPTIONS\\fR]\n.br\n"
       ".B refine-mesh \\-\\-xml\n"
    << ".SH DESCRIPTION\n"
    << roff(one_line(kProgramDescription)) << "\n"
    << ".PP\nVolumes: NRRD, NIfTI-1, MetaImage or a DICOM series directory. Meshes: OFF, OBJ, PLY, "
       "STL, legacy VTK and VTK XML PolyData (.vtp), in and out.\n"
    << ".SH OPTIONS\n";
  for (const Option& o : refine_mesh_options()) write_option(m, o);
  m << ".TP\n"
    << flag("--xml") << "\nPrint the 3D Slicer CLI module description.\n"
    << ".TP\n"
    << flag("--version") << "\nPrint the version.\n"
    << ".SH EXIT STATUS\n"
       ".TP\n0\nsuccess\n.TP\n1\nusage error\n.TP\n2\nbad input, or a file that cannot be read "
       "or written\n.TP\n3\ntarget not reached (the best mesh seen was still written)\n"
       ".TP\n4\ninternal failure\n"
    << ".SH SEE ALSO\n.BR make-phantom (1)\n";
  return m.str();
}

}  // namespace refine
