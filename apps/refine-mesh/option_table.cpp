// The option table of refine-mesh: each option once, with its help, default, range, Slicer
// element and report unit (see options.h for what is generated from it).
#include <cstdint>
#include <type_traits>
#include <utility>

#include "options.h"

namespace refine {
namespace {

// --max-voxels and --inaccuracy-triangles share one integer kind: std::size_t is
// std::uint64_t on the LP64 systems refine-mesh builds on (Debian's amd64, arm64).
static_assert(std::is_same_v<std::size_t, std::uint64_t>);

template <auto Member>
auto& field(RunConfig& c) {
  return c.*Member;
}
template <auto Member, auto Submember>
auto& subfield(RunConfig& c) {
  return (c.*Member).*Submember;
}

// A choice stored in an enum (or bool) field: the names and their values in one list.
template <auto Member, auto Submember = nullptr, class Value>
Choice choice(std::vector<std::pair<std::string, Value>> pairs) {
  auto at = [](auto& c) -> auto& {
    if constexpr (std::is_same_v<decltype(Submember), std::nullptr_t>)
      return c.*Member;
    else
      return (c.*Member).*Submember;
  };
  Choice ch;
  for (const auto& p : pairs) ch.names.push_back(p.first);
  ch.set = [pairs, at](RunConfig& c, std::size_t i) { at(c) = pairs[i].second; };
  ch.get = [pairs, at](const RunConfig& c) {
    std::size_t i = 0;
    while (i + 1 < pairs.size() && pairs[i].second != at(c)) ++i;
    return i;
  };
  return ch;
}

const char* smoothing_name(SmoothingKind k) {
  switch (k) {
    case SmoothingKind::Laplacian:
      return "laplacian";
    case SmoothingKind::Tangential:
      return "tangential";
    case SmoothingKind::Centroid:
      break;
  }
  return "centroid";
}

const SlicerGroup kFiles{"Input and output", false};
const SlicerGroup kTargets{"Targets", false};
const SlicerGroup kEdgeDetection{"Edge detection", true};
const SlicerGroup kProtocol{"Protocol", true};
const SlicerGroup kRepair{"Repair of the initial model", true};

SlicerElement slicer(const SlicerGroup& g, std::string label, std::string step = {}) {
  SlicerElement e;
  e.group = &g;
  e.label = std::move(label);
  e.step = std::move(step);
  return e;
}
SlicerElement slicer_file(std::string tag, std::string channel, std::string extensions,
                          std::string label) {
  SlicerElement e = slicer(kFiles, std::move(label));
  e.tag = std::move(tag);
  e.channel = std::move(channel);
  e.extensions = std::move(extensions);
  return e;
}

std::vector<Option> make_options() {
  using J = ReportValue;
  const auto inf = std::nullopt;
  return {
      Option("VOLUME", &field<&RunConfig::volume_path>,
             "Grey-scale volume: .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd or a DICOM directory")
          .must()
          .in_slicer(slicer_file("image", "input", "", "Scan")),
      Option("MESH", &field<&RunConfig::mesh_path>,
             "Initial triangle mesh in world (LPS) mm: .off, .obj, .ply, .stl, legacy .vtk\n"
             "or .vtp;\n"
             "a closed or open 2-manifold, consistently oriented. Polygons are\n"
             "fan-triangulated.\n"
             "Leave out with --init-threshold or --init-labels.")
          .in_slicer(slicer_file("geometry", "input", ".ply", "Initial model"))
          .reports([](const RunConfig&, const ResolvedOptions& r) { return J(r.mesh); }),
      Option("-o,--output", &field<&RunConfig::output_path>,
             "Output mesh; the format follows the extension: .vtk or .vtp (ParaView,\n"
             "Slicer; with per-vertex and per-triangle arrays), .ply (float quality\n"
             "properties for MeshLab), .stl, .obj, .off")
          .value("FILE")
          .must()
          .in_slicer(slicer_file("geometry", "output", ".vtk", "Refined model")),
      Option("--report", &field<&RunConfig::report_path>,
             "Write a JSON report: parameters, every step's row, q_area histograms")
          .value("FILE")
          .in_slicer(slicer_file("file", "output", ".json", "Report")),
      Option("--qc", &field<&RunConfig::qc_dir>,
             "Write QC pictures into this directory: q_area histogram before/after and the\n"
             "mesh contour over axial, coronal and sagittal slices (SVG)")
          .value("DIR"),
      Option("--progress",
             choice<&RunConfig::progress>(
                 std::vector<std::pair<std::string, ProgressMode>>{{"auto", ProgressMode::Auto},
                                                                   {"bar", ProgressMode::Bar},
                                                                   {"log", ProgressMode::Log},
                                                                   {"slicer", ProgressMode::Slicer},
                                                                   {"none", ProgressMode::None}}),
             "auto (a bar on a terminal, else throttled log lines), bar, log, slicer\n"
             "(<filter-progress> tags on stdout) or none")
          .value("MODE")
          .defaulted(),
      Option("--mesh-space",
             choice<&RunConfig::mesh_space>(
                 std::vector<std::pair<std::string, std::optional<CoordinateSpace>>>{
                     {"auto", std::nullopt},
                     {"lps", CoordinateSpace::LPS},
                     {"ras", CoordinateSpace::RAS}}),
             "Coordinates of MESH: auto (its SPACE=LPS/RAS tag as 3D Slicer writes it,\n"
             "else LPS), lps, or ras (ITK-SNAP and FreeSurfer meshes are RAS, untagged)")
          .value("SPACE")
          .defaulted()
          .reports([](const RunConfig& c, const ResolvedOptions&) {
            return J(std::string(c.mesh_space ? space_name(*c.mesh_space) : "auto"));
          }),
      Option("--output-space",
             choice<&RunConfig::output_space>(std::vector<std::pair<std::string, CoordinateSpace>>{
                 {"lps", CoordinateSpace::LPS}, {"ras", CoordinateSpace::RAS}}),
             "Coordinates of the output; the file is tagged SPACE=...")
          .value("SPACE")
          .defaulted()
          .reports([](const RunConfig& c, const ResolvedOptions&) {
            return J(std::string(space_name(c.output_space)));
          }),
      Option("--quality", &subfield<&RunConfig::protocol, &ProtocolParams::target_quality>,
             "Target mean triangle quality q_area (1 = equilateral)")
          .value("Q")
          .defaulted()
          .range(0.01, 0.99)
          .in_slicer(slicer(kTargets, "Target mean quality", "0.01")),
      Option("--min-angle", &subfield<&RunConfig::protocol, &ProtocolParams::target_min_angle_deg>,
             "Also require every triangle's smallest angle to reach this (degrees); the\n"
             "protocol stops when both targets hold, or exits 3 naming the one it missed")
          .value("DEG")
          .defaulted()
          .range(0, 59)
          .in("deg")
          .in_slicer(slicer(kTargets, "Minimum angle (degrees)", "1")),
      Option("--remesh", &field<&RunConfig::remesh>,
             "Resolution control: each cycle also splits edges above 4/3 and collapses edges\n"
             "below 4/5 of the target edge length (default: the input mesh's mean edge\n"
             "length), and smooths tangentially unless --smoothing says otherwise")
          .in_slicer(slicer(kTargets, "Control the resolution"))
          .reports([](const RunConfig&, const ResolvedOptions& r) { return J(r.remesh); }),
      Option("--edge-length", &field<&RunConfig::edge_length_mm>,
             "Target edge length (mm) for --remesh; implies --remesh unless 0 (the default)")
          .value("MM")
          .defaulted()
          .range(0, inf)
          .in("mm")
          .in_slicer(slicer(kTargets, "Target edge length (mm)"))
          .reports([](const RunConfig&, const ResolvedOptions& r) { return J(r.edge_length_mm); }),
      Option("--max-deviation", &subfield<&RunConfig::protocol, &ProtocolParams::max_deviation_mm>,
             "Adaptive sizing for --remesh (implies it): shorter edges where the surface\n"
             "bends, so that no edge strays more than this (mm) from the surface; the\n"
             "target edge length stays the largest, a quarter of it the smallest; 0: uniform")
          .value("MM")
          .defaulted()
          .range(0, inf)
          .in("mm")
          .in_slicer(slicer(kTargets, "Adaptive sizing: max deviation (mm)")),
      Option("--cut-handles", &field<&RunConfig::cut_handles_text>,
             "Cut handles whose tube has only three edges around (they keep needles that\n"
             "no swap or collapse can mend, and can block a hole's patch) and close both\n"
             "ends: genus - 1 each, logged and reported; a neck between two parts is never\n"
             "cut. auto: once a --remesh run that misses --min-angle has plateaued, every\n"
             "remeshing step cuts the tubes shorter round than 3 target edges at its worst\n"
             "triangles (kept only if the targets are then reached); and where holes the\n"
             "repair left open get no patch after the protocol, those within two rings of\n"
             "them; MM: every --remesh step cuts the tubes shorter round than MM (and the\n"
             "hole rule uses MM); off: never. Never cut: loops at a hub or a scan cap, or\n"
             "whose cut would cross the mesh. Unless off, cutting out the input's crossings\n"
             "may also take a handle through which the mesh crosses itself (one per place)")
          .value("auto|MM|off")
          .defaulted()
          .in_slicer(slicer(kTargets, "Cut thin handles (auto, mm or off)")),
      Option("--steps", &field<&RunConfig::steps>,
             "Run exactly this comma-separated sequence instead of the protocol, e.g.\n"
             "ED,ES,S,S,ED (ED edge detection, ES edge swap, S or SC centroid smoothing,\n"
             "SL Laplacian smoothing, ST tangential smoothing, RM split/collapse to\n"
             "--edge-length)")
          .value("LIST")
          .reports([](const RunConfig& c, const ResolvedOptions&) {
            return J(c.steps.empty() ? "protocol" : c.steps);
          }),
      Option("--init-threshold", &field<&RunConfig::init_threshold>,
             "No MESH: start from the iso-surface of VOLUME at this value (inside: values\n"
             ">= it; <= with --polarity dark-inside), a closed 2-manifold coarsened to\n"
             "--edge-length (default 2 voxel lengths); implies --remesh")
          .value("T"),
      Option("--init-labels", &field<&RunConfig::init_labels_path>,
             "No MESH: start from the surface of --label N in this label map (any\n"
             "geometry, in the same world space); implies --remesh")
          .value("FILE"),
      Option("--label", &field<&RunConfig::init_label>, "The label value for --init-labels")
          .value("N"),
      Option("--init-components",
             choice<&RunConfig::init_all_components>(
                 std::vector<std::pair<std::string, bool>>{{"largest", false}, {"all", true}}),
             "With --init-*: keep the largest connected surface or all")
          .value("WHICH")
          .defaulted(),
      Option("--init-keep-cavities", &field<&RunConfig::init_keep_cavities>,
             "With --init-*: keep enclosed cavities (outside voxels not connected to the\n"
             "scan's border, e.g. ventricles, marrow) as inner surfaces. By default they\n"
             "are filled before the iso-surface is made"),
      Option("--init-close", &field<&RunConfig::init_close_mm>,
             "With --init-*: morphological closing of the inside with a ball of this radius\n"
             "(mm; r/spacing voxels per axis) before the iso-surface: fills gaps and\n"
             "tunnels narrower than about twice the radius, removing the handles they\n"
             "make. 0: none")
          .value("MM")
          .defaulted()
          .range(0, inf)
          .in("mm"),
      Option("--init-open", &field<&RunConfig::init_open_mm>,
             "With --init-*: morphological opening of the inside with a ball of this radius\n"
             "(mm), after the closing: cuts bridges and handles thinner than about twice\n"
             "the radius. 0: none")
          .value("MM")
          .defaulted()
          .range(0, inf)
          .in("mm"),
      Option("--max-distance", &field<&RunConfig::max_distance_mm>,
             "D, the region of capture (mm): an upper bound on the distance between the\n"
             "initial mesh and the true boundary; also the coarsest scale. 0: 3 voxel\n"
             "lengths (the largest spacing)")
          .value("MM")
          .defaulted()
          .range(0, inf)
          .in("mm")
          .in_slicer(slicer(kEdgeDetection, "Region of capture (mm)"))
          .reports([](const RunConfig&, const ResolvedOptions& r) { return J(r.max_distance_mm); }),
      Option("--edge-mode",
             choice<&RunConfig::edge, &EdgeDetectorParams::mode>(
                 std::vector<std::pair<std::string, EdgeMode>>{{"accurate", EdgeMode::Accurate},
                                                               {"paper", EdgeMode::Paper}}),
             "accurate: sub-voxel refinement plus curvature and bias correction;\n"
             "paper: the paper's 5-sample rule, good to 0.25 voxel")
          .value("MODE")
          .defaulted()
          .in_slicer(slicer(kEdgeDetection, "Edge detector")),
      Option("--polarity",
             choice<&RunConfig::edge, &EdgeDetectorParams::polarity>(
                 std::vector<std::pair<std::string, Polarity>>{
                     {"auto", Polarity::Auto},
                     {"bright-inside", Polarity::BrightInside},
                     {"dark-inside", Polarity::DarkInside}}),
             "Which side of the mesh is bright: auto (vote of the image gradient against the\n"
             "mesh normals), bright-inside or dark-inside; keeps thin walls from capturing\n"
             "vertices on their far side")
          .value("SIDE")
          .defaulted()
          .in_slicer(slicer(kEdgeDetection, "Polarity")),
      Option("--scales-per-octave",
             &subfield<&RunConfig::edge, &EdgeDetectorParams::scales_per_octave>,
             "n in sigma_i = 2^(i/n) voxel lengths")
          .value("N")
          .defaulted()
          .range(1, 8)
          .in_slicer(slicer(kEdgeDetection, "Scales per octave", "1")),
      Option("--final-sigma", &subfield<&RunConfig::edge, &EdgeDetectorParams::final_sigma_voxels>,
             "Finest detection scale in voxel lengths (default: accurate 1.5, and at least\n"
             "the PSF's sigma; paper 1); the report gives it in mm")
          .value("V")
          .range(0.7, 4.0)
          .in("mm")
          .reports([](const RunConfig&, const ResolvedOptions& r) { return J(r.final_sigma_mm); }),
      Option("--psf", &field<&RunConfig::psf_text>,
             "The scanner's blur (Gaussian sigma of its point-spread function) for the\n"
             "curvature and bias corrections: auto (estimated from the image at its edges,\n"
             "per axis on anisotropic grids; logged and reported), a sigma in mm, or X,Y,Z\n"
             "in mm along the volume's grid axes")
          .value("auto|MM|X,Y,Z")
          .defaulted()
          .in_slicer(slicer(kEdgeDetection, "Point-spread function sigma (mm)")),
      Option("--no-curvature-correction", &field<&RunConfig::no_curvature_correction>,
             "Accurate mode: do not correct the curvature dislocation of the edge")
          .in_slicer(slicer(kEdgeDetection, "No curvature correction")),
      Option("--no-bias-correction", &field<&RunConfig::no_bias_correction>,
             "Accurate mode: do not correct for a smooth multiplicative intensity bias")
          .in_slicer(slicer(kEdgeDetection, "No bias correction")),
      Option("--smoothing",
             Choice{{"default", "centroid", "laplacian", "tangential"},
                    [](RunConfig& c, std::size_t i) {
                      // "default" (what Slicer passes when nothing was chosen) keeps the
                      // protocol's choice.
                      c.smoothing_given = i > 0;
                      const SmoothingKind kinds[] = {c.protocol.smoothing, SmoothingKind::Centroid,
                                                     SmoothingKind::Laplacian,
                                                     SmoothingKind::Tangential};
                      c.protocol.smoothing = kinds[i];
                    },
                    [](const RunConfig& c) -> std::size_t {
                      if (!c.smoothing_given) return 0;
                      return c.protocol.smoothing == SmoothingKind::Centroid    ? 1
                             : c.protocol.smoothing == SmoothingKind::Laplacian ? 2
                                                                                : 3;
                    }},
             "Smoother used by the protocol: default (centroid, or tangential with remeshing),\n"
             "centroid (S_C, the paper's), laplacian, or tangential (S_C within the tangent\n"
             "plane)")
          .value("KIND")
          .defaulted()
          .in_slicer(slicer(kProtocol, "Smoothing"))
          .reports([](const RunConfig&, const ResolvedOptions& r) {
            return J(std::string(smoothing_name(r.smoothing)));
          }),
      Option("--max-cycles", &subfield<&RunConfig::protocol, &ProtocolParams::max_cycles>,
             "Give up after this many ED/ES/S cycles (a second run after holes are filled\n"
             "gets at least half as many more)")
          .value("N")
          .defaulted()
          .range(1, 1000)
          .in_slicer(slicer(kProtocol, "Maximum cycles", "1")),
      Option("--inaccuracy-triangles",
             &subfield<&RunConfig::protocol, &ProtocolParams::inaccuracy_triangles>,
             "The table's inaccuracy column is the mean over at most this many evenly spaced\n"
             "triangles (0 = all; the full measure costs about one ED step per row)")
          .value("N")
          .defaulted()
          .in_slicer(slicer(kProtocol, "Triangles for the inaccuracy column")),
      Option("--threads", &field<&RunConfig::threads>,
             "Worker threads (0 = all cores); results do not change")
          .value("N")
          .defaulted()
          .range(0, 256)
          .in_slicer(slicer(kProtocol, "Threads", "1")),
      Option("--strict", &field<&RunConfig::strict>,
             "Refuse a MESH that is not a consistently oriented 2-manifold instead of\n"
             "repairing it (by default coincident vertices are welded, zero-area and duplicate\n"
             "triangles removed, non-manifold edges and vertices split into sheets, triangles\n"
             "oriented, closed components turned outward and small components dropped)")
          .in_slicer(slicer(kRepair, "Refuse instead of repairing")),
      Option("--min-component", &field<&RunConfig::min_component_triangles>,
             "Repair: drop components of MESH with fewer triangles than this (the largest\n"
             "is always kept; marching-cubes specks have 2-30)")
          .value("N")
          .defaulted()
          .range(1, 1 << 30)
          .in_slicer(slicer(kRepair, "Smallest component kept (triangles)", "10")),
      Option("--keep-holes", &field<&RunConfig::keep_holes>,
             "Repair: leave the holes of MESH open (by default every boundary loop is\n"
             "filled, and a loop where the scan cuts the object, all of it within D of the\n"
             "scan's border, gets a cap that ED leaves in place: output array scan_cap)")
          .in_slicer(slicer(kRepair, "Keep holes open")),
      Option("--max-voxels", &subfield<&RunConfig::volume_options, &VolumeReadOptions::max_voxels>,
             "Refuse volumes whose header claims more voxels (guards against corrupt headers)")
          .value("N")
          .defaulted(),
      Option("--allow-data-file-anywhere",
             &subfield<&RunConfig::volume_options, &VolumeReadOptions::allow_data_file_anywhere>,
             "Read a detached header's data file (NRRD 'data file', MetaImage\n"
             "ElementDataFile) even outside the header's directory (by default a header may\n"
             "not make refine-mesh read files elsewhere)"),
      Option("--binary", &field<&RunConfig::binary_output>, "Write PLY and STL outputs in binary"),
      Option("-q,--quiet", &field<&RunConfig::quiet>, "Print errors only (no table)"),
      Option("-v,--verbose", &field<&RunConfig::verbose>,
             "Print the effective parameters and details"),
  };
}

}  // namespace

const char* const kProgramSummary =
    "accurate, high-quality triangle meshes from 3D grey-scale scans";
const char* const kProgramDescription =
    "Moves a coarse triangle mesh onto the grey-value edges of a 3D scan and improves its\n"
    "triangles (de Bruin et al.'s ED/ES/S protocol: scale-space edge detection, accurate to a\n"
    "small fraction of a voxel, valence-driven edge swaps, centroid smoothing, optional\n"
    "remeshing) until a target mean quality is reached. Coordinates are world millimetres\n"
    "(LPS), as ITK reads the volume's spacing, origin and direction.";

const std::vector<Option>& refine_mesh_options() {
  static const std::vector<Option> options = make_options();
  return options;
}

}  // namespace refine
