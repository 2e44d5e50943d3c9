#pragma once
// The QC page of one run: DIR/index.html, self-contained (inline PNG and SVG, no network, no
// script), with summary.json and thumbnail.png beside it for the batch index (batch_index.h).
// It shows the inputs and parameters, the step table, slices through the mesh centre and
// through the worst-fitting vertex with the contour drawn over them, the surface from three
// sides coloured by edge fit and by q_area, histograms (q_area and smallest angle before and
// after, edge fit), the blur and wall measures where the run has them, every warning, and the
// exit status in words.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "refine/ops/edge_detector.h"
#include "refine/protocol/protocol.h"
#include "refine/volume/volume.h"

namespace refine {

struct QcRunInfo {
  std::string name;                                         // the run, for titles: the mesh's name
  std::vector<std::pair<std::string, std::string>> inputs;  // role, path
  std::vector<std::pair<std::string, std::string>> parameters;  // name, value as JSON text
  int exit_code = 0;
  std::string exit_status;  // the exit code in words
  std::vector<std::string> warnings;
  // Measures other stages add when they exist; shown as "not measured" otherwise.
  std::optional<Vec3> blur_sigma_mm;      // the PSF sigma per grid axis the run used
  bool blur_estimated = false;            // read from the image (--psf auto), not given
  std::vector<double> wall_thickness_mm;  // per vertex; empty: not measured
  int threads = 0;
};

// Throws IoError naming `directory` unless it is a directory or can be made one (its nearest
// existing ancestor a writable directory): checked before the work, not found after it.
void check_qc_directory(const std::string& directory);

// Creates `directory` if missing; every file is written atomically.
void write_qc_page(const std::string& directory, const Volume& volume, const Mesh& initial,
                   const ProtocolResult& result, const ScaleSpaceEdgeDetector& detector,
                   const QcRunInfo& info);

}  // namespace refine
