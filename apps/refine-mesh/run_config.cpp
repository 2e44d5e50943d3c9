#include "run_config.h"

#include <CLI/CLI.hpp>
#include <cctype>
#include <iostream>
#include <map>

#include "slicer_xml.h"

namespace refine {

std::optional<int> parse_command_line(int argc, char** argv, RunConfig& c) {
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--xml") {
      std::cout << slicer_module_xml();
      return kSuccess;
    }
  CLI::App app{
      "refine-mesh " REFINE_VERSION
      ": moves a coarse triangle mesh onto the grey-value edges of a 3D scan and improves its\n"
      "triangles (de Bruin et al.'s ED/ES/S protocol). Coordinates are world millimetres (LPS),\n"
      "as ITK reads the volume's spacing, origin and direction.\n\n"
      "Example:  refine-mesh vol.nrrd init.off --quality 0.8 -o out.off\n\n"
      "Exit codes: 0 success; 1 usage error; 2 bad input or unreadable/unwritable file;\n"
      "3 quality target not reached (best mesh still written); 4 internal failure.",
      "refine-mesh"};
  app.set_version_flag("--version", std::string("refine-mesh ") + REFINE_VERSION);
  // Handled before parsing (it needs no VOLUME); listed here for --help.
  app.add_flag("--xml", "Print the 3D Slicer CLI module description (SlicerExecutionModel XML)");
  std::map<std::string, ProgressMode> progress_modes{{"auto", ProgressMode::Auto},
                                                     {"bar", ProgressMode::Bar},
                                                     {"log", ProgressMode::Log},
                                                     {"slicer", ProgressMode::Slicer},
                                                     {"none", ProgressMode::None}};
  app.add_option("--progress", c.progress,
                 "auto (a bar on a terminal, else throttled log lines), bar, log, slicer\n"
                 "(<filter-progress> tags on stdout) or none")
      ->transform(CLI::CheckedTransformer(progress_modes, CLI::ignore_case));
  app.add_option("VOLUME", c.volume_path,
                 "Grey-scale volume: .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd or a DICOM directory")
      ->required();
  app.add_option("MESH", c.mesh_path,
                 "Initial triangle mesh in world (LPS) mm: .off, .obj, .ply, .stl or legacy .vtk;\n"
                 "a closed or open 2-manifold, consistently oriented. Polygons are\n"
                 "fan-triangulated.\n"
                 "Leave out with --init-threshold or --init-labels.");
  app.add_option("-o,--output", c.output_path,
                 "Output mesh; the format follows the extension: .vtk or .vtp (ParaView,\n"
                 "Slicer; with per-vertex and per-triangle arrays), .ply (float quality\n"
                 "properties for MeshLab), .stl, .obj, .off")
      ->required();
  std::string mesh_space = "auto";
  app.add_option("--mesh-space", mesh_space,
                 "Coordinates of MESH: auto (its SPACE=LPS/RAS tag as 3D Slicer writes it,\n"
                 "else LPS), lps, or ras (ITK-SNAP and FreeSurfer meshes are RAS, untagged)")
      ->check(CLI::IsMember({"auto", "lps", "ras"}, CLI::ignore_case));
  std::map<std::string, CoordinateSpace> spaces{{"lps", CoordinateSpace::LPS},
                                                {"ras", CoordinateSpace::RAS}};
  app.add_option("--output-space", c.output_space,
                 "Coordinates of the output (default lps); the file is tagged SPACE=...")
      ->transform(CLI::CheckedTransformer(spaces, CLI::ignore_case));
  app.add_option("--quality", c.protocol.target_quality,
                 "Target mean triangle quality q_area (1 = equilateral)")
      ->default_val(0.8)
      ->check(CLI::Range(0.01, 0.99));
  app.add_option("--max-distance", c.max_distance_mm,
                 "D, the region of capture (mm): an upper bound on the distance between the\n"
                 "initial mesh and the true boundary; also the coarsest scale. Default: 3 voxel\n"
                 "lengths (the largest spacing), also when 0 is given")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--steps", c.steps,
                 "Run exactly this comma-separated sequence instead of the protocol, e.g.\n"
                 "ED,ES,S,S,ED (ED edge detection, ES edge swap, S or SC centroid smoothing,\n"
                 "SL Laplacian smoothing, ST tangential smoothing, RM split/collapse to\n"
                 "--edge-length)");
  app.add_option("--init-threshold", c.init_threshold,
                 "No MESH: start from the iso-surface of VOLUME at this value (inside: values\n"
                 ">= it; <= with --polarity dark-inside), a closed 2-manifold coarsened to\n"
                 "--edge-length (default 2 voxel lengths); implies --remesh");
  app.add_option("--init-labels", c.init_labels_path,
                 "No MESH: start from the surface of --label N in this label map (any\n"
                 "geometry, in the same world space); implies --remesh");
  app.add_option("--label", c.init_label, "The label value for --init-labels");
  std::map<std::string, bool> components{{"largest", false}, {"all", true}};
  app.add_option("--init-components", c.init_all_components,
                 "With --init-*: keep the largest connected surface (default) or all")
      ->transform(CLI::CheckedTransformer(components, CLI::ignore_case));
  app.add_option("--min-angle", c.protocol.target_min_angle_deg,
                 "Also require every triangle's smallest angle to reach this (degrees); the\n"
                 "protocol stops when both targets hold, or exits 3 naming the one it missed")
      ->default_val(0.0)
      ->check(CLI::Range(0.0, 59.0));
  app.add_flag("--remesh", c.remesh,
               "Resolution control: each cycle also splits edges above 4/3 and collapses edges\n"
               "below 4/5 of the target edge length (default: the input mesh's mean edge\n"
               "length), and smooths tangentially unless --smoothing says otherwise");
  app.add_option("--edge-length", c.edge_length_mm,
                 "Target edge length (mm) for --remesh; implies --remesh unless 0 (the default)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-deviation", c.protocol.max_deviation_mm,
                 "Adaptive sizing for --remesh (implies it): shorter edges where the surface\n"
                 "bends, so that no edge strays more than this (mm) from the surface; the\n"
                 "target edge length stays the largest, a quarter of it the smallest; 0: uniform")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--qc", c.qc_dir,
                 "Write a QC page into this directory (index.html, self-contained): slices with\n"
                 "the contour, the surface coloured by edge fit and q_area, histograms, warnings;\n"
                 "`refine-mesh qc-index DIR... -o PAGE` gathers many runs' pages");
  app.add_option("--report", c.report_path,
                 "Write a JSON report: parameters, every step's row, q_area histograms");
  std::map<std::string, EdgeMode> modes{{"accurate", EdgeMode::Accurate},
                                        {"paper", EdgeMode::Paper}};
  app.add_option("--edge-mode", c.edge.mode,
                 "accurate (default): sub-voxel refinement plus curvature and bias correction;\n"
                 "paper: the paper's 5-sample rule, good to 0.25 voxel")
      ->transform(CLI::CheckedTransformer(modes, CLI::ignore_case));
  std::map<std::string, Polarity> polarities{{"auto", Polarity::Auto},
                                             {"bright-inside", Polarity::BrightInside},
                                             {"dark-inside", Polarity::DarkInside}};
  app.add_option("--polarity", c.edge.polarity,
                 "Which side of the mesh is bright: auto (vote of the image gradient against the "
                 "mesh normals), bright-inside or dark-inside; keeps thin walls from capturing "
                 "vertices on their far side")
      ->transform(CLI::CheckedTransformer(polarities, CLI::ignore_case));
  app.add_option("--scales-per-octave", c.edge.scales_per_octave,
                 "n in sigma_i = 2^(i/n) voxel lengths")
      ->default_val(3)
      ->check(CLI::Range(1, 8));
  app.add_option("--final-sigma", c.edge.final_sigma_voxels,
                 "Finest detection scale in voxel lengths (default: 1.5 accurate, 1 paper)")
      ->check(CLI::Range(0.7, 4.0));
  app.add_option("--psf", c.psf_text,
                 "The scanner's blur (Gaussian sigma of its point-spread function, mm) for the\n"
                 "curvature and bias corrections: auto (estimated from the image at its edges,\n"
                 "per axis on anisotropic grids; logged and reported), one sigma, or X,Y,Z\n"
                 "along the volume's grid axes")
      ->default_val("auto")
      ->check([](const std::string& text) {
        try {
          parse_point_spread(text);
          return std::string();
        } catch (const std::exception& e) {
          return std::string(e.what());
        }
      });
  bool no_curvature = false, no_bias = false;
  app.add_flag("--no-curvature-correction", no_curvature,
               "Accurate mode: do not correct the curvature dislocation of the edge");
  app.add_flag("--no-bias-correction", no_bias,
               "Accurate mode: do not correct for a smooth multiplicative intensity bias");
  std::string smoothing = "default";
  app.add_option(
         "--smoothing", smoothing,
         "Smoother used by the protocol: default (centroid, or tangential with remeshing),\n"
         "centroid (S_C, the paper's), laplacian, or tangential (S_C within the tangent\n"
         "plane)")
      ->check(CLI::IsMember({"default", "centroid", "laplacian", "tangential"}, CLI::ignore_case));
  app.add_option("--max-cycles", c.protocol.max_cycles, "Give up after this many ED/ES/S cycles")
      ->default_val(30)
      ->check(CLI::Range(1, 1000));
  app.add_option("--inaccuracy-triangles", c.protocol.inaccuracy_triangles,
                 "The table's inaccuracy column is the mean over at most this many evenly spaced "
                 "triangles (0 = all; the full measure costs about one ED step per row)")
      ->default_val(5000);
  app.add_option("--max-voxels", c.volume_options.max_voxels,
                 "Refuse volumes whose header claims more voxels (guards against corrupt headers)")
      ->default_val(std::uint64_t{1} << 30);
  app.add_flag("--binary", c.binary_output, "Write PLY and STL outputs in binary");
  app.add_flag("--allow-data-file-anywhere", c.volume_options.allow_data_file_anywhere,
               "Read a detached header's data file (NRRD 'data file', MetaImage\n"
               "ElementDataFile) even outside the header's directory (by default a header may\n"
               "not make refine-mesh read files elsewhere)");
  app.add_flag("--strict", c.strict,
               "Refuse a MESH that is not a consistently oriented 2-manifold instead of\n"
               "repairing it (by default coincident vertices are welded, zero-area and duplicate\n"
               "triangles removed, non-manifold edges and vertices split into sheets, triangles\n"
               "oriented, closed components turned outward and small components dropped)");
  app.add_option("--min-component", c.min_component_triangles,
                 "Repair: drop components of MESH with fewer triangles than this (the largest\n"
                 "is always kept; marching-cubes specks have 2-30)")
      ->default_val(50)
      ->check(CLI::Range(1, 1 << 30));
  app.add_option("--threads", c.threads, "Worker threads (0 = all cores); results do not change")
      ->default_val(0)
      ->check(CLI::Range(0, 256));
  app.add_flag("-q,--quiet", c.quiet, "Print errors only (no table)");
  app.add_flag("-v,--verbose", c.verbose, "Print the effective parameters and details");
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
  for (char& ch : smoothing) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  // "default" (what 3D Slicer passes when the user chose nothing) keeps the protocol's choice.
  c.smoothing_given = smoothing != "default";
  if (smoothing == "centroid") c.protocol.smoothing = SmoothingKind::Centroid;
  if (smoothing == "laplacian") c.protocol.smoothing = SmoothingKind::Laplacian;
  if (smoothing == "tangential") c.protocol.smoothing = SmoothingKind::Tangential;
  // An explicit sequence is judged by a target only when one was asked for.
  c.protocol.targets_apply_to_steps =
      app.count("--quality") > 0 || c.protocol.target_min_angle_deg > 0;
  if (mesh_space == "lps" || mesh_space == "LPS") c.mesh_space = CoordinateSpace::LPS;
  if (mesh_space == "ras" || mesh_space == "RAS") c.mesh_space = CoordinateSpace::RAS;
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
  if (c.edge_length_mm > 0 || c.protocol.max_deviation_mm > 0) c.remesh = true;
  c.edge.psf = parse_point_spread(c.psf_text);
  c.edge.correct_curvature = !no_curvature;
  c.edge.correct_bias = !no_bias;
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
