#include "qc_index_command.h"

#include <CLI/CLI.hpp>
#include <iostream>

#include "refine/qc/batch_index.h"
#include "run_config.h"

int run_qc_index(int argc, char** argv) {
  CLI::App app{
      "refine-mesh qc-index: one page over many runs' --qc directories, a sortable row per run "
      "(thumbnail, mean q_area, smallest angle, edge fit, exit code, warnings) linking each "
      "run's page; failed runs are marked"};
  std::vector<std::string> dirs;
  std::string output;
  app.add_option("dirs", dirs, "The runs' QC directories (each written by --qc)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("-o,--output", output, "The batch page to write (HTML)")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? refine::kSuccess : refine::kUsage;
  }
  try {
    const int failed = refine::write_batch_index(output, dirs);
    std::cout << "wrote " << output << ": " << dirs.size() << " runs, " << failed << " failed\n";
    return refine::kSuccess;
  } catch (const std::exception& e) {
    std::cerr << "refine-mesh qc-index: " << e.what() << "\n";
    return refine::kBadInput;
  }
}
