#include "run_config.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <type_traits>

#include "man_page.h"
#include "options.h"
#include "refine/core/errors.h"
#include "slicer_xml.h"

namespace refine {

namespace {

std::string lower(std::string s) {
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// --cut-handles: auto, off (or 0) or a loop length in mm.
bool parse_handle_cut(const std::string& text, ProtocolParams& p) {
  const std::string t = lower(text);
  p.cut_handles_where_needed = t == "auto";
  p.max_handle_perimeter_mm = 0;
  if (t == "auto" || t == "off") return true;
  char* end = nullptr;
  const double mm = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0' || !std::isfinite(mm) || mm < 0) return false;
  p.max_handle_perimeter_mm = mm;
  return true;
}

// The option's bounds as one check that names them.
CLI::Validator range_check(const Option& o) {
  const std::optional<double> lo = o.minimum, hi = o.maximum;
  const std::string desc = lo && hi         ? "[" + number_text(*lo) + ", " + number_text(*hi) + "]"
                           : lo && *lo == 0 ? std::string("non-negative")
                           : lo             ? ">= " + number_text(*lo)
                                            : "<= " + number_text(*hi);
  return CLI::Validator(
      [lo, hi, desc](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "'" + text + "' is not a number";
        if ((lo && !(v >= *lo)) || (hi && !(v <= *hi)))
          return text + (lo && hi ? " is not in " : " is not ") + desc;
        return std::string();
      },
      desc);
}

// Registers one option of the table; a choice is parsed into `choice_text` first.
void add_to(CLI::App& app, const Option& o, RunConfig& c, std::string& choice_text) {
  CLI::Option* opt = std::visit(
      [&](const auto& target) -> CLI::Option* {
        using T = std::decay_t<decltype(target)>;
        if constexpr (std::is_same_v<T, Choice>) {
          return app.add_option(o.names, choice_text, o.help)
              ->check(CLI::IsMember(target.names, CLI::ignore_case));
        } else if constexpr (std::is_same_v<T, bool& (*)(RunConfig&)>) {
          return app.add_flag(o.names, target(c), o.help);
        } else {
          return app.add_option(o.names, target(c), o.help);
        }
      },
      o.target);
  if (o.minimum || o.maximum) opt->check(range_check(o));
  if (!o.default_value.empty()) opt->default_val(o.default_value);
  if (o.required) opt->required();
}

}  // namespace

std::optional<int> parse_command_line(int argc, char** argv, RunConfig& c) {
  // Handled before parsing: they need no VOLUME.
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--xml") {
      std::cout << slicer_module_xml();
      return kSuccess;
    }
    if (std::string(argv[i]) == "--man") {
      std::cout << man_page();
      return kSuccess;
    }
  }
  CLI::App app{std::string("refine-mesh ") + REFINE_VERSION + ": " + kProgramDescription +
                   "\n\n"
                   "Example:  refine-mesh vol.nrrd init.off --quality 0.8 -o out.off\n\n"
                   "Exit codes: 0 success; 1 usage error; 2 bad input or unreadable/unwritable "
                   "file;\n3 quality target not reached (best mesh still written); 4 internal "
                   "failure.",
               "refine-mesh"};
  app.set_version_flag("--version", std::string("refine-mesh ") + REFINE_VERSION);
  app.add_flag("--xml", "Print the 3D Slicer CLI module description (SlicerExecutionModel XML)");
  app.add_flag("--man", "Print the man page (roff)")->group("");  // for the build, not users
  const std::vector<Option>& options = refine_mesh_options();
  std::vector<std::string> choice_text(options.size());
  for (std::size_t i = 0; i < options.size(); ++i) add_to(app, options[i], c, choice_text[i]);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "refine-mesh: " << e.what() << " (see --help)\n";
    return kUsage;
  }
  for (std::size_t i = 0; i < options.size(); ++i)
    if (const Choice* ch = options[i].choice(); ch && !choice_text[i].empty()) {
      const std::string name = lower(choice_text[i]);
      ch->set(c, std::find(ch->names.begin(), ch->names.end(), name) - ch->names.begin());
    }
  // An explicit sequence is judged by a target only when one was asked for.
  c.protocol.targets_apply_to_steps =
      app.count("--quality") > 0 || c.protocol.target_min_angle_deg > 0;
  const int sources =
      !c.mesh_path.empty() + c.init_threshold.has_value() + !c.init_labels_path.empty();
  if (sources != 1) {
    std::cerr << "refine-mesh: give exactly one of MESH, --init-threshold T or --init-labels "
                 "FILE (see --help)\n";
    return kUsage;
  }
  if (!c.init_labels_path.empty() != c.init_label.has_value()) {
    std::cerr << "refine-mesh: --init-labels and --label N go together (see --help)\n";
    return kUsage;
  }
  if (!c.mesh_path.empty() && (c.init_keep_cavities || c.init_close_mm > 0 || c.init_open_mm > 0)) {
    std::cerr << "refine-mesh: --init-keep-cavities, --init-close and --init-open shape the "
                 "surface of --init-threshold or --init-labels; a MESH is used as it is (see "
                 "--help)\n";
    return kUsage;
  }
  if (c.edge_length_mm > 0 || c.protocol.max_deviation_mm > 0) c.remesh = true;
  try {
    c.edge.psf = parse_point_spread(c.psf_text);
  } catch (const InvalidParameter& e) {
    std::cerr << "refine-mesh: " << e.what() << " (see --help)\n";
    return kUsage;
  }
  if (!parse_handle_cut(c.cut_handles_text, c.protocol)) {
    std::cerr << "refine-mesh: --cut-handles takes auto, off or a length in mm (0: off), not '"
              << c.cut_handles_text << "' (see --help)\n";
    return kUsage;
  }
  c.edge.correct_curvature = !c.no_curvature_correction;
  c.edge.correct_bias = !c.no_bias_correction;
  c.edge.threads = c.threads;
  c.protocol.threads = c.threads;
  if (c.quiet && c.verbose) {
    std::cerr << "refine-mesh: --quiet and --verbose exclude each other\n";
    return kUsage;
  }
  return std::nullopt;
}

double capture_distance_mm(const RunConfig& c, const Volume& volume) {
  return c.max_distance_mm > 0 ? c.max_distance_mm : 3 * volume.max_spacing();
}

}  // namespace refine
