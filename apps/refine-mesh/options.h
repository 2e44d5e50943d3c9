#pragma once
// The options of refine-mesh, each declared once (option_table.cpp). From this table come the
// CLI11 registration with its checks (run_config.cpp), the 3D Slicer module description
// (slicer_xml.cpp), the man page (man_page.cpp) and the report's `parameters` (run_report.cpp).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "run_config.h"

namespace refine {

// A panel of the Slicer module; advanced panels start collapsed.
struct SlicerGroup {
  const char* label;
  bool advanced;
};

// How an option appears in the SlicerExecutionModel description. Numbers, flags and choices
// get the element of their type (float, integer, boolean, string-enumeration); files name
// theirs (image, geometry, file) with a channel and extensions.
struct SlicerElement {
  const SlicerGroup* group = nullptr;
  std::string label;
  std::string tag;         // empty: from the option's type
  std::string channel;     // files: input or output
  std::string extensions;  // files: the extension Slicer hands over or expects
  std::string step;        // numbers: the slider's step
};

// A choice among names, and how the chosen index reaches the configuration.
struct Choice {
  std::vector<std::string> names;
  std::function<void(RunConfig&, std::size_t)> set;
  std::function<std::size_t(const RunConfig&)> get;
};

// Where the parsed value is stored.
using OptionTarget =
    std::variant<bool& (*)(RunConfig&), int& (*)(RunConfig&), std::size_t& (*)(RunConfig&),
                 double& (*)(RunConfig&), std::optional<double>& (*)(RunConfig&),
                 std::string& (*)(RunConfig&), Choice>;

// A value as the report shows it.
using ReportValue = std::variant<std::nullptr_t, bool, std::int64_t, double, std::string>;

// What the run made of options whose values depend on the inputs: the report shows the values
// used, not the zeros that stand for "from the input".
struct ResolvedOptions {
  std::string mesh;  // the MESH file, or how the start was made from the scan
  double max_distance_mm = 0, final_sigma_mm = 0, edge_length_mm = 0;
  bool remesh = false;
  SmoothingKind smoothing = SmoothingKind::Centroid;
};

struct Option {
  // CLI11 names ("--quality", "-o,--output"); a positional is its upper-case name ("VOLUME").
  std::string names;
  OptionTarget target;
  std::string help;           // lines broken for --help; the man page and Slicer join them
  std::string value_name;     // in the man page's synopsis of the option: MM, N, FILE
  std::string default_value;  // set before parsing; empty: none
  std::optional<double> minimum, maximum;
  bool required = false;
  std::string unit;  // the report key's suffix: "mm" makes --max-distance's key max_distance_mm
  std::optional<SlicerElement> slicer;  // empty: not offered in Slicer
  // The value the report shows when it is not the configured one; null: the configured one.
  ReportValue (*reported)(const RunConfig&, const ResolvedOptions&) = nullptr;

  Option(std::string names_, OptionTarget target_, std::string help_);
  Option& value(std::string name);
  // The default is what a default-constructed RunConfig holds (the in-class defaults of the
  // parameter structs), so that the library and the command line cannot disagree.
  Option& defaulted();
  Option& range(std::optional<double> min, std::optional<double> max);
  Option& must() {
    required = true;
    return *this;
  }
  Option& in(std::string unit_suffix);
  Option& in_slicer(SlicerElement element);
  Option& reports(ReportValue (*f)(const RunConfig&, const ResolvedOptions&));

  bool positional() const { return names.rfind('-', 0) != 0; }
  std::string long_flag() const;   // "output" for "-o,--output"; empty for a positional
  std::string report_key() const;  // the long flag with '_' for '-', then "_" + unit
  bool is_flag() const { return std::holds_alternative<bool& (*)(RunConfig&)>(target); }
  const Choice* choice() const { return std::get_if<Choice>(&target); }
};

const std::vector<Option>& refine_mesh_options();

// What every text generated from the table starts from.
extern const char* const kProgramSummary;      // one line
extern const char* const kProgramDescription;  // a paragraph

// The option's value as the run used it: `reported` if the option has it, else the configured
// value (null for an unset optional number or an empty text).
ReportValue reported_value(const Option& option, const RunConfig& config,
                           const ResolvedOptions& resolved);

// A number as the table's texts show it: integers without a decimal point.
std::string number_text(double v);
// A text of the table on one line (the man page and Slicer break lines themselves).
std::string one_line(std::string text);

}  // namespace refine
