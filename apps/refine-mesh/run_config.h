#pragma once
// The command line of refine-mesh, parsed into one plain struct.
#include <optional>
#include <string>

#include "progress.h"
#include "refine/mesh/mesh_space.h"
#include "refine/ops/edge_detector.h"
#include "refine/protocol/protocol.h"
#include "refine/volume/volume_io.h"

namespace refine {

struct RunConfig {
  std::string volume_path, mesh_path, output_path, report_path, qc_dir;
  std::string steps;           // empty: the protocol
  double max_distance_mm = 0;  // 0: 3 voxel lengths
  bool remesh = false;         // resolution control (set by --remesh or --edge-length)
  double edge_length_mm = 0;   // 0 with remesh: the input mesh's mean edge length
  bool smoothing_given = false;
  bool no_curvature_correction = false, no_bias_correction = false;  // copied into `edge`
  // Starting without a mesh (MESH empty): a threshold of VOLUME, or a label of a label map.
  std::optional<double> init_threshold;
  std::string init_labels_path;
  std::optional<double> init_label;
  bool init_all_components = false;
  // Topology control of the inside-mask before its iso-surface (mask/topology_control.h).
  bool init_keep_cavities = false;
  double init_close_mm = 0, init_open_mm = 0;  // 0: no closing / opening
  // Coordinate systems of the files (the work is in LPS): auto reads the input's SPACE tag.
  std::optional<CoordinateSpace> mesh_space;  // empty: auto
  CoordinateSpace output_space = CoordinateSpace::LPS;
  ProgressMode progress = ProgressMode::Auto;
  EdgeDetectorParams edge;
  std::string psf_text = "auto";          // --psf, parsed into edge.psf
  std::string cut_handles_text = "auto";  // --cut-handles, parsed into protocol
  ProtocolParams protocol;
  VolumeReadOptions volume_options;
  bool binary_output = false;
  // The input mesh as given: refuse what is not a consistently oriented 2-manifold instead of
  // repairing it.
  bool strict = false;
  int min_component_triangles = 50;  // repair: smaller components are dropped
  bool keep_holes = false;           // repair: leave boundary loops open
  bool quiet = false, verbose = false;
  int threads = 0;
};

// Exit codes, documented in --help and the README.
enum ExitCode { kSuccess = 0, kUsage = 1, kBadInput = 2, kTargetNotReached = 3, kInternal = 4 };

// Parses argv with the options of options.h. Returns an exit code when the program should
// stop now (--help, --version, --xml, --man, usage errors, which are printed here), otherwise
// fills `config`.
std::optional<int> parse_command_line(int argc, char** argv, RunConfig& config);

// D in mm: --max-distance, or 3 voxel lengths (the largest spacing) when it is 0.
double capture_distance_mm(const RunConfig& config, const Volume& volume);

}  // namespace refine
